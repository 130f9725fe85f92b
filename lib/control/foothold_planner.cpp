#include "control/foothold_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlopt.hpp>

#include "common/cancel.hpp"
#include "common/errors.hpp"

namespace hopstab::control {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

struct PlanObjective {
  const FootholdPlanner* planner;
  const FootholdOptions* o;
  const models::Model* inner;
  double x0;
  const Vec* s0;
  int ni;
  int horizon;
  int evals = 0;
  double best = kInf;
  std::vector<double> best_x;
};

double PlanCost(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;
  auto* ob = static_cast<PlanObjective*>(data);
  // A stop request or the point's cap ends the search (caught in RunNelderMead).
  if (cancel::Poll() != Outcome::kOk) throw nlopt::forced_stop();
  ++ob->evals;
  const int N = ob->horizon;
  Vec s = *ob->s0, u(ob->ni);
  double xa = ob->x0, j = 0, xd_prev = s[1], xd_last = s[1];
  for (int i = 0; i < N; ++i) {
    for (int c = 0; c < ob->ni; ++c) u[c] = x[i * ob->ni + c];
    const models::MapResult r = ob->inner->Map(s, u);
    if (!r.status.ok()) {
      j += ob->o->apex.fail_cost * (N - i);
      break;
    }
    const double d = ob->planner->NearestDistance(ob->planner->FootX(xa, s, u, r.td_time));
    const double dy = r.next[0] - ob->o->y_des;
    j += d * d + ob->o->w_y * dy * dy + ob->planner->BoxPenalty(r.next);
    xa += r.step_length;
    s = r.next;
    xd_prev = xd_last;
    xd_last = s[1];
    if (i == N - 1) j += ob->o->w_xdot * (xd_last - xd_prev) * (xd_last - xd_prev);
  }
  if (!(j == j)) j = ob->o->apex.fail_cost * N;
  if (j < ob->best) {
    ob->best = j;
    ob->best_x.assign(x, x + n);
  }
  return j;
}

// Nelder-Mead from x with fresh-simplex polish passes while they lower the cost.
void RunNelderMead(PlanObjective& ob, std::vector<double> x, const std::vector<double>& lo,
                   const std::vector<double>& hi, const std::vector<double>& step,
                   const ApexControlOptions& a, int max_evals) {
  const int start = ob.evals;
  for (int pass = 0; pass <= a.polish && ob.evals - start < max_evals; ++pass) {
    const double before = ob.best;
    if (pass > 0) x = ob.best_x;
    nlopt::opt opt(nlopt::LN_NELDERMEAD, unsigned(x.size()));
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(PlanCost, &ob);
    opt.set_xtol_rel(a.xtol_rel);
    opt.set_ftol_abs(a.ftol_abs);
    opt.set_maxeval(std::max(1, max_evals - (ob.evals - start)));
    opt.set_initial_step(step);
    double f = 0;
    try {
      opt.optimize(x, f);
    } catch (const std::exception&) {
      // roundoff_limited, forced_stop, ...: keep the best point seen
    }
    if (pass > 0 && !(ob.best < before - a.ftol_abs)) break;
  }
}
}  // namespace

FootholdPlanner::FootholdPlanner(FootholdOptions o, const models::Model& probe,
                                 const std::string& file)
    : o_(std::move(o)) {
  feet_ = probe.AsFootPlacement();
  if (!feet_ || !probe.Info().Reports(models::StandardOutput::kTdTime) ||
      !probe.Info().Reports(models::StandardOutput::kStepLength))
    throw ConfigError(file, "job.analysis",
                      "foothold planning needs the foot_placement capability and the td_time "
                      "and step_length outputs; model " +
                          probe.Name() + " lacks them");
  std::sort(o_.footholds.begin(), o_.footholds.end());
}

double FootholdPlanner::FootX(double x, const Vec& s, const Vec& u, double td_time) const {
  return feet_->FootX(x, s, u, td_time);
}

double FootholdPlanner::NearestDistance(double x_f) const {
  const auto& f = o_.footholds;
  if (f.empty()) return 0.0;
  auto it = std::lower_bound(f.begin(), f.end(), x_f);
  double d = kInf;
  if (it != f.end()) d = *it - x_f;
  if (it != f.begin()) d = std::min(d, x_f - *(it - 1));
  return d;
}

double FootholdPlanner::BoxPenalty(const Vec& s) const {
  double p = 0;
  for (long c = 0; c < o_.state_lower.size() && c < s.size(); ++c) {
    const double v =
        std::max(0.0, o_.state_lower[c] - s[c]) + std::max(0.0, s[c] - o_.state_upper[c]);
    p += v * v;
  }
  return o_.w_bound * p;
}

ControllerState FootholdPlanner::Start(const models::Model& m, const Vec& s0) const {
  (void)s0;
  const int ni = int(m.Inputs().size()), N = o_.horizon;
  ControllerState st;
  st.memory.resize(1 + ni * N);
  st.memory[0] = 0.0;
  Vec u = m.NominalInput();
  for (int c = 0; c < ni; ++c) u[c] = std::clamp(u[c], o_.apex.lower[c], o_.apex.upper[c]);
  for (int i = 0; i < N; ++i) st.memory.segment(1 + i * ni, ni) = u;
  return st;
}

Status FootholdPlanner::Decide(const models::Model& m, const Vec& s, ControllerState& st, Vec* u,
                               DecisionInfo* info) const {
  const int ni = int(m.Inputs().size()), N = o_.horizon, n = ni * N;
  if (st.memory.size() != 1 + n) st = Start(m, s);
  const MapView inner(m, o_.apex.inner);
  PlanObjective ob{this, &o_, &inner, st.memory[0], &s, ni, N, 0, kInf, {}};
  std::vector<double> x(n), lo(n), hi(n), step(n);
  for (int i = 0; i < N; ++i)
    for (int c = 0; c < ni; ++c) {
      const int k = i * ni + c;
      lo[k] = o_.apex.lower[c];
      hi[k] = o_.apex.upper[c];
      // The previous plan shifted by one step, its last step repeated.
      x[k] = std::clamp(st.memory[1 + std::min(i + 1, N - 1) * ni + c], lo[k], hi[k]);
      step[k] = o_.apex.init_step * (hi[k] - lo[k]);
      if (x[k] + step[k] > hi[k]) step[k] = -step[k];
    }
  const auto t0 = std::chrono::steady_clock::now();
  const double j0 = PlanCost(unsigned(n), x.data(), nullptr, &ob);
  // Greedy plan: one step at a time with horizon 1 from the predicted apex, starting each step
  // from xs; overwrites xs with the steps it finds.
  auto greedy = [&](std::vector<double>& xs) {
    Vec sg = s, ug(ni);
    double xg = st.memory[0];
    for (int i = 0; i < N; ++i) {
      PlanObjective g{this, &o_, &inner, xg, &sg, ni, 1, 0, kInf, {}};
      std::vector<double> xi(xs.begin() + i * ni, xs.begin() + (i + 1) * ni);
      std::vector<double> li(lo.begin(), lo.begin() + ni), hi1(hi.begin(), hi.begin() + ni),
          si(step.begin(), step.begin() + ni);
      RunNelderMead(g, xi, li, hi1, si, o_.apex, o_.apex.max_evals / N);
      // No input of that search gave a successful step: restart from points on the diagonal
      // of the bound box (as SolveApex does), lo + f (hi - lo), f = (j + 1/2) / restarts.
      for (int j = 0; j < o_.apex.restarts && !(g.best < o_.apex.fail_cost); ++j) {
        const double f = (j + 0.5) / o_.apex.restarts;
        for (int c = 0; c < ni; ++c) xi[c] = li[c] + f * (hi1[c] - li[c]);
        RunNelderMead(g, xi, li, hi1, si, o_.apex, o_.apex.max_evals / N);
      }
      ob.evals += g.evals;
      if (g.best_x.empty()) break;
      std::copy(g.best_x.begin(), g.best_x.end(), xs.begin() + i * ni);
      for (int c = 0; c < ni; ++c) ug[c] = g.best_x[c];
      const models::MapResult r = inner.Map(sg, ug);
      if (!r.status.ok()) break;
      xg += r.step_length;
      sg = r.next;
    }
  };
  // Signs of the simplex steps for a start point (a step that would leave the box is flipped).
  auto steps_for = [&](const std::vector<double>& xs) {
    std::vector<double> sp(n);
    for (int k = 0; k < n; ++k) {
      sp[k] = std::fabs(step[k]);
      if (xs[k] + sp[k] > hi[k]) sp[k] = -sp[k];
    }
    return sp;
  };
  if (j0 >= o_.apex.fail_cost) {
    // The shifted plan fails within the horizon (always at the first apex for long horizons):
    // start from the greedy plan instead, so that Nelder-Mead does not start on the flat
    // failure plateau.
    greedy(x);
    step = steps_for(x);
    PlanCost(unsigned(n), x.data(), nullptr, &ob);
  }
  RunNelderMead(ob, x, lo, hi, step, o_.apex, o_.apex.max_evals);
  const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
  if (info) {
    info->iterations = ob.evals;
    info->cost = ob.best;
    info->wall_seconds = dt.count();  // provenance only
  }
  // No plan whose first step succeeds in the inner model (a failing first step costs
  // fail_cost * N): no feasible input.
  if (ob.best_x.empty() || !(ob.best < o_.apex.fail_cost * N))
    return Status::Fail(Outcome::kOptimizerFailed, "foothold planner: no feasible first step");
  for (int k = 0; k < n; ++k) st.memory[1 + k] = ob.best_x[k];
  *u = st.memory.segment(1, ni);
  Status r = Status::Ok();
  r.iterations = ob.evals;
  r.residual = ob.best;
  return r;
}

}  // namespace hopstab::control
