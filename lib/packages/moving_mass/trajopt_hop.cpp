#include "packages/moving_mass/trajopt_hop.hpp"

#include <algorithm>
#include <cmath>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>
#include <limits>
#include <mutex>

#include "common/cancel.hpp"

namespace hopstab::control {
namespace {
using models::MovingMass;
using Vec6 = MovingMass::Vec6;
constexpr double kInf = std::numeric_limits<double>::infinity();
// IPOPT's representation of an infinite bound (above its nlp_upper_bound_inf default 1e19).
constexpr double kIpoptInf = 2e19;

bool Flight(int d) { return d == MovingMass::kD1 || d == MovingMass::kD2; }
bool MoverFree(int d) { return d == MovingMass::kD2 || d == MovingMass::kD3; }
}  // namespace

const ParamSpecBinder<TrajOptOptions>& TrajOptOptions::Spec() {
  using O = TrajOptOptions;
  static const ParamSpecBinder<O> s = [] {
    ParamSpecBinder<O> b;
    b.Count(&O::n_flight, "n_flight", "Hermite-Simpson segments per flight phase")
        .AtLeast(2)
        .AtMost(1000);
    b.Count(&O::n_stance, "n_stance", "Hermite-Simpson segments per ground phase")
        .AtLeast(2)
        .AtMost(1000);
    b.Real(&O::tol, "ipopt_tol", "1", "IPOPT tol (scaled NLP error)").Above(0).Below(1);
    b.Count(&O::max_iter, "ipopt_max_iter", "IPOPT max_iter").AtLeast(1).AtMost(1e6);
    b.Real(&O::u_scale, "u_scale", "N", "force scaling of the NLP variables").Above(0);
    b.Real(&O::t_phase_min, "t_phase_min", "s", "shortest phase").Above(0);
    b.Real(&O::t_phase_max, "t_phase_max", "s", "longest phase").Above(0);
    b.Count(&O::exact_hessian, "exact_hessian",
            "1: exact Hessian of the Lagrangian; 0: limited-memory quasi-Newton")
        .AtLeast(0)
        .AtMost(1);
    b.Count(&O::print_level, "ipopt_print_level", "IPOPT print_level").AtLeast(0).AtMost(12);
    b.Real(&O::y_margin, "y_margin", "m",
           "the optimal hop keeps the mover this far from the ends of its stroke")
        .AtLeast(0);
    b.Real(&O::delta_margin, "delta_margin", "m",
           "the optimal hop keeps the lower spring this far from its solid length")
        .AtLeast(0);
    b.Real(&O::y_guess_frac, "y_guess_frac", "1",
           "single spring cold start: mover at this fraction of its stroke")
        .Above(0)
        .Below(1);
    return b;
  }();
  return s;
}

const ParamTable& TrajOptOptions::Table() {
  static const ParamTable t = Spec().Table();
  return t;
}

TrajOptOptions TrajOptOptions::FromParams(const ParamSet& p) { return Spec().Make(p, ""); }

std::vector<int> HopDomains(const models::MovingMassParams& p) {
  if (p.springs == 2) return {MovingMass::kD1, MovingMass::kD3, MovingMass::kD4, MovingMass::kD1};
  return {MovingMass::kD2, MovingMass::kD3, MovingMass::kD2};
}

HopTranscription::HopTranscription(const MovingMass& mm, double h_f, const TrajOptOptions& opt)
    : mm_(mm), h_f_(h_f), opt_(opt) {
  const models::MovingMassParams& pp = mm.params();
  dom_ = HopDomains(pp);
  const int P = int(dom_.size());
  int off = 0;
  for (int p = 0; p < P; ++p) {
    n_.push_back(Flight(dom_[p]) ? opt.n_flight : opt.n_stance);
    off_.push_back(off);
    off += 7 * (2 * n_[p] + 1);
    n_defects_ += 12 * n_[p];
  }
  t_off_ = off;
  n_vars_ = off + P;

  // Variable bounds.
  x_l_.assign(n_vars_, -kIpoptInf);
  x_u_.assign(n_vars_, kIpoptInf);
  const double wmax = pp.u_max / opt.u_scale;
  for (int p = 0; p < P; ++p) {
    const int d = dom_[p], np = 2 * n_[p] + 1;
    for (int i = 0; i < np; ++i) {
      if (MoverFree(d)) {
        x_l_[W(p, i)] = -wmax;
        x_u_[W(p, i)] = wmax;
        // Stroke limits, except where the phase starts or ends with the mover on its stop.
        const int prev = dom_[(p + P - 1) % P], next = dom_[(p + 1) % P];
        const bool at_stop = (i == 0 && !MoverFree(prev)) || (i == np - 1 && !MoverFree(next));
        if (!at_stop) {
          // A cycle that never reaches the stop keeps the margin from both ends.
          x_l_[X(p, i, MovingMass::kY)] = pp.springs == 1 ? opt.y_margin : 0.0;
          x_u_[X(p, i, MovingMass::kY)] = pp.y_max - opt.y_margin;
        }
      } else {
        x_l_[W(p, i)] = x_u_[W(p, i)] = 0.0;
      }
      if (!Flight(d)) x_u_[X(p, i, MovingMass::kDelta)] = pp.delta_solid - opt.delta_margin;
    }
    x_l_[T(p)] = opt.t_phase_min;
    x_u_[T(p)] = opt.t_phase_max;
  }

  // Linear constraints.
  const double us = opt.u_scale;
  auto foot = [&](int p, int i) {
    LinRow r;
    r.coef = {{X(p, i, MovingMass::kZb), 1.0}, {X(p, i, MovingMass::kDelta), 1.0}};
    r.c0 = -pp.l_b;
    return r;
  };
  auto ground = [&](int p, int i) {
    const MovingMass::DomainDyn& dd = mm.dyn(dom_[p]);
    LinRow r;
    for (int j = 0; j < 6; ++j) r.coef.push_back({X(p, i, j), dd.n_x[j]});
    r.coef.push_back({W(p, i), dd.n_u * us});
    r.c0 = dd.n_0;
    return r;
  };
  auto stop = [&](int p, int i) {
    const MovingMass::DomainDyn& dd = mm.dyn(dom_[p]);
    LinRow r;
    for (int j = 0; j < 6; ++j) r.coef.push_back({X(p, i, j), dd.s_x[j]});
    r.coef.push_back({W(p, i), dd.s_u * us});
    r.c0 = dd.s_0;
    return r;
  };
  for (int p = 0; p < P; ++p) {
    const int d = dom_[p], np = 2 * n_[p] + 1;
    for (int i = 1; i < np - 1; ++i) {
      if (Flight(d)) {
        LinRow r = foot(p, i);
        r.lo = 0.0;
        r.hi = kIpoptInf;
        AddLinear(r);
      } else {
        LinRow r = ground(p, i);
        r.lo = 0.0;
        r.hi = kIpoptInf;
        AddLinear(r);
        if (d == MovingMass::kD4) {
          LinRow s = stop(p, i);
          s.lo = 0.0;
          s.hi = kIpoptInf;
          AddLinear(s);
        }
      }
    }
    if (p + 1 < P) {
      // Guard of the transition p -> p+1 at the phase's last point.
      const int e = np - 1, next = dom_[p + 1];
      LinRow r;
      if (Flight(d) && !Flight(next)) {
        r = foot(p, e);
      } else if (d == MovingMass::kD3 && next == MovingMass::kD4) {
        r.coef = {{X(p, e, MovingMass::kY), 1.0}};
      } else {
        r = ground(p, e);
      }
      r.lo = r.hi = 0.0;
      AddLinear(r);
      // Continuity through the reset of eq. (7) (identity where nothing jumps).
      const MovingMass::Mat6& R = mm.dyn(next).reset;
      for (int j = 0; j < 6; ++j) {
        LinRow c;
        c.coef.push_back({X(p + 1, 0, j), 1.0});
        for (int k = 0; k < 6; ++k)
          if (R(j, k) != 0.0) c.coef.push_back({X(p, e, k), -R(j, k)});
        c.lo = c.hi = 0.0;
        AddLinear(c);
      }
    }
  }
  // The force is continuous in playback time (a jump at a nominal phase end would make the
  // played-back apex map non-smooth where the perturbed event falls near it), except at
  // touch-down, where the playback clock restarts at an event anyway. Skipped where both
  // sides are on the stop (u fixed at 0 there).
  for (int p = 0; p < P; ++p) {
    const int q = (p + 1) % P;
    if (Flight(dom_[p]) && !Flight(dom_[q])) continue;
    if (!MoverFree(dom_[p]) && !MoverFree(dom_[q])) continue;
    LinRow c;
    c.coef = {{W(p, 2 * n_[p]), 1.0}, {W(q, 0), -1.0}};
    c.lo = c.hi = 0.0;
    AddLinear(c);
  }
  // Periodicity: the hop returns to the apex it started from.
  const int last = P - 1, e = 2 * n_[last];
  for (int j = 0; j < 6; ++j) {
    LinRow c;
    c.coef = {{X(0, 0, j), 1.0}, {X(last, e, j), -1.0}};
    c.lo = c.hi = 0.0;
    AddLinear(c);
  }
  // Apex: zb' = 0 and foot clearance h_f.
  {
    LinRow a;
    a.coef = {{X(0, 0, MovingMass::kZbd), 1.0}};
    a.lo = a.hi = 0.0;
    AddLinear(a);
    LinRow h = foot(0, 0);
    h.lo = h.hi = h_f;
    AddLinear(h);
  }
  n_cons_ = n_defects_ + int(lin_.size());

  // Jacobian structure: defects (per segment, 12 rows x [x_a w_a x_m w_m x_b w_b T]), then
  // the linear rows.
  int row = 0;
  for (int p = 0; p < P; ++p) {
    for (int k = 0; k < n_[p]; ++k) {
      for (int r = 0; r < 12; ++r) {
        for (int pt = 0; pt < 3; ++pt)
          for (int c = 0; c < 7; ++c) {
            jac_rows_.push_back(row + r);
            jac_cols_.push_back(X(p, 2 * k + pt, c));
          }
        jac_rows_.push_back(row + r);
        jac_cols_.push_back(T(p));
      }
      row += 12;
    }
  }
  for (const LinRow& r : lin_) {
    for (const auto& [col, v] : r.coef) {
      (void)v;
      jac_rows_.push_back(row);
      jac_cols_.push_back(col);
    }
    ++row;
  }
  // Hessian structure (lower triangle; T_p comes after every variable of its phase).
  for (int p = 0; p < P; ++p) {
    const int np = 2 * n_[p] + 1;
    hess_t_start_.push_back(int(hess_rows_.size()));
    for (int v = off_[p]; v < off_[p] + 7 * np; ++v) {
      hess_rows_.push_back(T(p));
      hess_cols_.push_back(v);
    }
    hess_w_start_.push_back(int(hess_rows_.size()));
    for (int i = 0; i < np; ++i) {
      hess_rows_.push_back(W(p, i));
      hess_cols_.push_back(W(p, i));
    }
  }
}

void HopTranscription::Bounds(double* x_l, double* x_u, double* g_l, double* g_u) const {
  std::copy(x_l_.begin(), x_l_.end(), x_l);
  std::copy(x_u_.begin(), x_u_.end(), x_u);
  for (int i = 0; i < n_defects_; ++i) g_l[i] = g_u[i] = 0.0;
  for (size_t r = 0; r < lin_.size(); ++r) {
    g_l[n_defects_ + r] = lin_[r].lo;
    g_u[n_defects_ + r] = lin_[r].hi;
  }
}

namespace {
// Simpson weight of point i of 2n+1 (times h/6): 1 at the ends, 2 at inner nodes, 4 at
// midpoints.
double SimpsonWeight(int i, int np) {
  if (i % 2 == 1) return 4.0;
  return (i == 0 || i == np - 1) ? 1.0 : 2.0;
}
}  // namespace

double HopTranscription::Objective(const double* v) const {
  double J = 0.0;
  for (size_t p = 0; p < dom_.size(); ++p) {
    const int np = 2 * n_[p] + 1;
    double s = 0.0;
    for (int i = 0; i < np; ++i) s += SimpsonWeight(i, np) * v[W(p, i)] * v[W(p, i)];
    J += v[T(p)] / (6.0 * n_[p]) * s;
  }
  return J;
}

void HopTranscription::Gradient(const double* v, double* grad) const {
  std::fill(grad, grad + n_vars_, 0.0);
  for (size_t p = 0; p < dom_.size(); ++p) {
    const int np = 2 * n_[p] + 1;
    const double Tp = v[T(p)], k = 1.0 / (6.0 * n_[p]);
    double s = 0.0;
    for (int i = 0; i < np; ++i) {
      const double wt = SimpsonWeight(i, np), w = v[W(p, i)];
      s += wt * w * w;
      grad[W(p, i)] = 2.0 * Tp * k * wt * w;
    }
    grad[T(p)] = k * s;
  }
}

void HopTranscription::Constraints(const double* v, double* g) const {
  const double us = opt_.u_scale;
  int row = 0;
  for (size_t p = 0; p < dom_.size(); ++p) {
    const MovingMass::DomainDyn& dd = mm_.dyn(dom_[p]);
    const double h = v[T(p)] / n_[p];
    auto xv = [&](int i) { return Eigen::Map<const Vec6>(v + X(p, i, 0)); };
    auto f = [&](int i) -> Vec6 { return dd.A * xv(i) + dd.b * (us * v[W(p, i)]) + dd.c; };
    for (int k = 0; k < n_[p]; ++k) {
      const int a = 2 * k, m = a + 1, b = a + 2;
      const Vec6 fa = f(a), fm = f(m), fb = f(b);
      const Vec6 cm = xv(m) - 0.5 * (xv(a) + xv(b)) - h / 8.0 * (fa - fb);
      const Vec6 cs = xv(b) - xv(a) - h / 6.0 * (fa + 4.0 * fm + fb);
      for (int j = 0; j < 6; ++j) {
        g[row + j] = cm[j];
        g[row + 6 + j] = cs[j];
      }
      row += 12;
    }
  }
  for (const LinRow& r : lin_) {
    double s = r.c0;
    for (const auto& [col, c] : r.coef) s += c * v[col];
    g[row++] = s;
  }
}

void HopTranscription::JacobianValues(const double* v, double* vals) const {
  const double us = opt_.u_scale;
  int e = 0;
  for (size_t p = 0; p < dom_.size(); ++p) {
    const MovingMass::DomainDyn& dd = mm_.dyn(dom_[p]);
    const int N = n_[p];
    const double h = v[T(p)] / N;
    const Vec6 bw = dd.b * us;
    auto xv = [&](int i) { return Eigen::Map<const Vec6>(v + X(p, i, 0)); };
    auto f = [&](int i) -> Vec6 { return dd.A * xv(i) + bw * v[W(p, i)] + dd.c; };
    for (int k = 0; k < N; ++k) {
      const int a = 2 * k, m = a + 1, b = a + 2;
      const Vec6 fa = f(a), fm = f(m), fb = f(b);
      const Vec6 dTm = -(fa - fb) / (8.0 * N);
      const Vec6 dTs = -(fa + 4.0 * fm + fb) / (6.0 * N);
      for (int r = 0; r < 12; ++r) {
        const bool mid = r < 6;
        const int i = mid ? r : r - 6;
        // Coefficients of x_a, x_m, x_b in the row (identity part, A part), and of w.
        double id[3], ca[3];
        if (mid) {
          id[0] = -0.5, id[1] = 1.0, id[2] = -0.5;
          ca[0] = -h / 8.0, ca[1] = 0.0, ca[2] = h / 8.0;
        } else {
          id[0] = -1.0, id[1] = 0.0, id[2] = 1.0;
          ca[0] = -h / 6.0, ca[1] = -4.0 * h / 6.0, ca[2] = -h / 6.0;
        }
        for (int pt = 0; pt < 3; ++pt) {
          for (int c = 0; c < 6; ++c) vals[e++] = (c == i ? id[pt] : 0.0) + ca[pt] * dd.A(i, c);
          vals[e++] = ca[pt] * bw[i];
        }
        vals[e++] = mid ? dTm[i] : dTs[i];
      }
    }
  }
  for (const LinRow& r : lin_)
    for (const auto& [col, c] : r.coef) {
      (void)col;
      vals[e++] = c;
    }
}

void HopTranscription::HessianValues(const double* v, double sigma, const double* lambda,
                                     double* vals) const {
  const double us = opt_.u_scale;
  std::fill(vals, vals + hess_rows_.size(), 0.0);
  int row = 0;
  for (size_t p = 0; p < dom_.size(); ++p) {
    const MovingMass::DomainDyn& dd = mm_.dyn(dom_[p]);
    const int N = n_[p], np = 2 * N + 1;
    const Vec6 bw = dd.b * us;
    double* hT = vals + hess_t_start_[p];  // d2/dT dv for v in the phase, v - off_[p]
    double* hW = vals + hess_w_start_[p];
    const double k6 = 1.0 / (6.0 * N), k8 = 1.0 / (8.0 * N);
    for (int i = 0; i < np; ++i) {
      const double wt = SimpsonWeight(i, np);
      hW[i] += sigma * 2.0 * v[T(p)] * k6 * wt;
      hT[7 * i + 6] += sigma * 2.0 * k6 * wt * v[W(p, i)];
    }
    for (int k = 0; k < N; ++k) {
      const int a = 2 * k, m = a + 1, b = a + 2;
      const Eigen::Map<const Vec6> lm(lambda + row), ls(lambda + row + 6);
      const Vec6 Atm = dd.A.transpose() * lm, Ats = dd.A.transpose() * ls;
      const double bm = bw.dot(lm), bs = bw.dot(ls);
      // mid: -(T/(8N)) (f_a - f_b); simpson: -(T/(6N)) (f_a + 4 f_m + f_b).
      const double ca_m[3] = {-k8, 0.0, k8}, ca_s[3] = {-k6, -4.0 * k6, -k6};
      const int pts[3] = {a, m, b};
      for (int q = 0; q < 3; ++q) {
        double* h = hT + 7 * pts[q];
        for (int c = 0; c < 6; ++c) h[c] += ca_m[q] * Atm[c] + ca_s[q] * Ats[c];
        h[6] += ca_m[q] * bm + ca_s[q] * bs;
      }
      row += 12;
    }
  }
}

std::vector<double> HopTranscription::Pack(const OptimalHop& hop) const {
  std::vector<double> v(n_vars_, 0.0);
  for (size_t p = 0; p < dom_.size(); ++p) {
    const HopPhase& ph = hop.phases[p];
    for (int i = 0; i < 2 * n_[p] + 1; ++i) {
      for (int c = 0; c < 6; ++c) v[X(p, i, c)] = ph.x[i][c];
      v[W(p, i)] = ph.u[i] / opt_.u_scale;
    }
    v[T(p)] = ph.T;
  }
  return v;
}

OptimalHop HopTranscription::Unpack(const double* v) const {
  OptimalHop hop;
  hop.h_f = h_f_;
  for (size_t p = 0; p < dom_.size(); ++p) {
    HopPhase ph;
    ph.domain = dom_[p];
    ph.n = n_[p];
    ph.T = v[T(p)];
    for (int i = 0; i < 2 * n_[p] + 1; ++i) {
      ph.x.push_back(Eigen::Map<const Vec6>(v + X(p, i, 0)));
      ph.u.push_back(v[W(p, i)] * opt_.u_scale);
    }
    hop.phases.push_back(std::move(ph));
  }
  hop.cost = Objective(v) * opt_.u_scale * opt_.u_scale;
  hop.max_violation = MaxViolation(v);
  return hop;
}

double HopTranscription::MaxViolation(const double* v) const {
  double worst = 0.0;
  for (int i = 0; i < n_vars_; ++i) worst = std::max({worst, x_l_[i] - v[i], v[i] - x_u_[i]});
  std::vector<double> g(n_cons_), gl(n_cons_), gu(n_cons_), xl(n_vars_), xu(n_vars_);
  Constraints(v, g.data());
  Bounds(xl.data(), xu.data(), gl.data(), gu.data());
  for (int i = 0; i < n_cons_; ++i) worst = std::max({worst, gl[i] - g[i], g[i] - gu[i]});
  return worst;
}

namespace {
// Phase-split recording of a hybrid simulation.
struct PhaseRecorder {
  struct Seg {
    int domain;
    std::vector<double> t;
    std::vector<Vec6> x;
  };
  std::vector<Seg> segs;
  void Step(int d, double t, const MovingMass::State& x) {
    if (segs.empty() || segs.back().domain != d) segs.push_back({d, {}, {}});
    segs.back().t.push_back(t);
    segs.back().x.push_back(models::MovingMassSystem::Q(x));
  }
  void Event(int, int, double, const MovingMass::State&) { segs.push_back({-1, {}, {}}); }
};

Vec6 Interp(const std::vector<double>& t, const std::vector<Vec6>& x, double tq) {
  if (tq <= t.front()) return x.front();
  if (tq >= t.back()) return x.back();
  const size_t j = size_t(std::upper_bound(t.begin(), t.end(), tq) - t.begin());
  const double r = (tq - t[j - 1]) / (t[j] - t[j - 1]);
  return (1.0 - r) * x[j - 1] + r * x[j];
}
}  // namespace

OptimalHop InitialGuess(const models::MovingMassModel& model, double h_f,
                        const TrajOptOptions& opt) {
  OptimalHop hop;
  hop.h_f = h_f;
  const models::MovingMassParams& pp = model.params();
  const std::vector<int> doms = HopDomains(pp);
  // Double spring: the passive hop. Single spring: the mover held by the actuator at
  // y_guess_frac * y_max (the locked hop D1 -> D4 -> D1, whose stop force is the holding force).
  models::MovingMassParams gp = pp;
  gp.mover_locked = pp.springs == 1;
  const models::MovingMass mm(gp);
  const models::MovingMassSystem sys(mm, nullptr);
  MovingMass::State x0{};
  x0[MovingMass::kY] = pp.springs == 1 ? opt.y_guess_frac * pp.y_max : 0.0;
  x0[MovingMass::kZb] = pp.l_b + h_f;
  PhaseRecorder rec;
  rec.Step(MovingMass::kD1, 0.0, x0);
  const auto sim = hybrid::Simulate(sys, MovingMass::kD1, 0.0, x0, model.integrator(), rec);
  // Merge: drop empty segments (an Event starts a segment that the next Step fills).
  std::vector<PhaseRecorder::Seg> segs;
  for (auto& s : rec.segs)
    if (s.domain >= 0 && !s.t.empty()) segs.push_back(std::move(s));
  if (sim.outcome != Outcome::kSectionReached || segs.size() != doms.size()) {
    hop.status = Status::Fail(Outcome::kOptimizerFailed,
                              "cold-start hop did not follow the domain sequence");
    return hop;
  }
  for (size_t p = 0; p < doms.size(); ++p) {
    const auto& s = segs[p];
    HopPhase ph;
    ph.domain = doms[p];
    ph.n = Flight(doms[p]) ? opt.n_flight : opt.n_stance;
    ph.T = std::max(s.t.back() - s.t.front(), opt.t_phase_min);
    for (int i = 0; i <= 2 * ph.n; ++i) {
      const double t = s.t.front() + ph.T * i / (2.0 * ph.n);
      const Vec6 x = Interp(s.t, s.x, t);
      ph.x.push_back(x);
      // The holding force replaces the stop's constraint force (single spring).
      ph.u.push_back(pp.springs == 1 ? mm.StopForce(s.domain, x, 0.0) : 0.0);
    }
    hop.phases.push_back(std::move(ph));
  }
  hop.status = Status::Ok();
  return hop;
}

namespace {
class HopTnlp : public Ipopt::TNLP {
 public:
  HopTnlp(const HopTranscription& tr, std::vector<double> x0) : tr_(tr), x0_(std::move(x0)) {}
  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = tr_.NumVars();
    m = tr_.NumCons();
    nnz_jac = tr_.NnzJac();
    nnz_h = tr_.NnzHess();
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index,
                       Ipopt::Number* gl, Ipopt::Number* gu) override {
    tr_.Bounds(xl, xu, gl, gu);
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    std::copy(x0_.begin(), x0_.end(), x);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = tr_.Objective(x);
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    tr_.Gradient(x, g);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    tr_.Constraints(x, g);
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (!values) {
      std::copy(tr_.JacRows().begin(), tr_.JacRows().end(), iRow);
      std::copy(tr_.JacCols().begin(), tr_.JacCols().end(), jCol);
    } else {
      tr_.JacobianValues(x, values);
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number sigma, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* iRow,
              Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (!values) {
      std::copy(tr_.HessRows().begin(), tr_.HessRows().end(), iRow);
      std::copy(tr_.HessCols().begin(), tr_.HessCols().end(), jCol);
    } else {
      tr_.HessianValues(x, sigma, lambda, values);
    }
    return true;
  }
  // Between iterations: false ends the solve (User_Requested_Stop) on a stop request or the
  // point's wall-clock cap (common/cancel.hpp); the point is then not stored as a result.
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    return cancel::Poll() == Outcome::kOk;
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    x_.assign(x, x + n);
  }
  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  std::vector<double> x_;

 private:
  const HopTranscription& tr_;
  std::vector<double> x0_;
};
}  // namespace

OptimalHop SolveOptimalHop(const models::MovingMassModel& model, double h_f,
                           const TrajOptOptions& opt, const OptimalHop* warm) {
  const HopTranscription tr(model.mm(), h_f, opt);
  OptimalHop guess;
  if (warm && warm->status.ok() && warm->phases.size() == HopDomains(model.params()).size()) {
    guess = *warm;
  } else {
    guess = InitialGuess(model, h_f, opt);
    if (!guess.status.ok()) return guess;
  }
  // One IPOPT solve at a time in the process: Debian's IPOPT solves its linear systems with the
  // sequential MUMPS (libmumps-seq), whose Fortran state is global, so two solves on two sweep
  // threads corrupt each other (double free / SIGSEGV in 4 of 4 runs of jobs/moving_mass_table1.ini
  // with --threads 2 and job.chunk = 1). The lock covers the application's whole life (MUMPS
  // is torn down when `app` goes). Results do not depend on the order the solves take.
  static std::mutex ipopt_mutex;
  const std::lock_guard<std::mutex> one_solve_at_a_time(ipopt_mutex);
  Ipopt::SmartPtr<HopTnlp> nlp = new HopTnlp(tr, tr.Pack(guess));
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", opt.print_level);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", opt.tol);
  app->Options()->SetIntegerValue("max_iter", opt.max_iter);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  app->Options()->SetStringValue("hessian_approximation",
                                 opt.exact_hessian ? "exact" : "limited-memory");
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    OptimalHop f;
    f.status = Status::Fail(Outcome::kOptimizerFailed, "IPOPT failed to initialise");
    return f;
  }
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(nlp);
  OptimalHop hop = nlp->x_.empty() ? guess : tr.Unpack(nlp->x_.data());
  hop.h_f = h_f;
  hop.iterations = Ipopt::IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : 0;
  if (st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level) {
    hop.status = Status::Ok();
  } else if (const Outcome c = cancel::Poll(); c != Outcome::kOk) {
    hop.status = Status::Fail(c, "IPOPT stopped: stop request or wall-clock cap");
  } else {
    hop.status =
        Status::Fail(Outcome::kOptimizerFailed, "IPOPT returned status " + std::to_string(int(st)));
  }
  hop.status.iterations = hop.iterations;
  hop.status.residual = hop.max_violation;
  return hop;
}

HopMetrics Evaluate(const MovingMass& mm, const OptimalHop& hop) {
  HopMetrics m;
  const double km2 = mm.params().k_m * mm.params().k_m;
  for (const HopPhase& ph : hop.phases) {
    const int np = 2 * ph.n + 1;
    const double k = ph.T / (6.0 * ph.n);
    for (int i = 0; i < np; ++i) {
      const double wt = SimpsonWeight(i, np), u = ph.u[i], yd = ph.x[i][MovingMass::kYd];
      m.f_max = std::max(m.f_max, std::fabs(u));
      m.e_mech += k * wt * std::fabs(u * yd);
      m.e_elec += k * wt * std::fabs(u * yd + u * u / km2);
      m.act_work += k * wt * u * yd;
      m.cost += k * wt * u * u;
    }
    m.hop_time += ph.T;
    if (MoverFree(ph.domain) && !Flight(ph.domain)) m.actuation_time += ph.T;
  }
  return m;
}

models::Playback MakePlayback(const OptimalHop& hop) {
  models::Playback pb;
  const size_t P = hop.phases.size();
  double t = 0.0;
  for (size_t q = 1; q <= P; ++q) {
    const HopPhase& ph = hop.phases[q % P];
    models::Playback::Phase out;
    out.t0 = t;
    out.T = ph.T;
    out.n = ph.n;
    out.u = ph.u;
    for (const Vec6& x : ph.x) {
      out.y.push_back(x[MovingMass::kY]);
      out.yd.push_back(x[MovingMass::kYd]);
    }
    pb.phases.push_back(std::move(out));
    t += ph.T;
    if (q == P - 1) pb.tau_apex = t;
  }
  return pb;
}

models::Vec ApexSection(const OptimalHop& hop) {
  const Vec6& x = hop.phases.front().x.front();
  models::Vec s(5);
  s << x[MovingMass::kZb], x[MovingMass::kY], x[MovingMass::kYd], x[MovingMass::kDelta],
      x[MovingMass::kDeltad];
  return s;
}

}  // namespace hopstab::control
