#include "packages/moving_mass/moving_mass.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/errors.hpp"

namespace hopstab::models {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
using MM = MovingMass;
}  // namespace

const ParamSpecBinder<MovingMassParams>& MovingMassParams::Spec() {
  using P = MovingMassParams;
  static const ParamSpecBinder<P> b = [] {
    ParamSpecBinder<P> s;
    s.Real(&P::m_b, "m_b", "kg", "body mass M_b").Above(0);
    s.Real(&P::m_m, "m_m", "kg", "mover mass M_m").Above(0);
    s.Real(&P::m_f, "m_f", "kg", "foot mass M_f").Above(0);
    s.Real(&P::k_p, "k_p", "N/m", "parallel (upper) spring stiffness (springs = 2)").AtLeast(0);
    s.Real(&P::k_s, "k_s", "N/m", "series (lower) spring stiffness").Above(0);
    s.Real(&P::c_b, "c_b", "N s/m", "body damping (rails)").AtLeast(0);
    s.Real(&P::c_p, "c_p", "N s/m", "parallel spring damping (springs = 2)").AtLeast(0);
    s.Derived("c_p_single", "N s/m", "mover-body damping of the single-spring robot (springs = 1)")
        .Default(5.0)
        .AtLeast(0);
    s.Real(&P::c_s, "c_s", "N s/m", "series spring damping").AtLeast(0);
    s.Real(&P::g, "g", "m/s^2", "gravitational acceleration").Above(0);
    s.Real(&P::l_b, "l_b", "m",
           "body height above the foot at rest spring lengths (origin of z_b only)")
        .Above(0);
    s.Real(&P::y_max, "y_max", "m", "mover stroke: 0 <= y <= y_max").Above(0);
    s.Real(&P::delta_solid, "delta_solid", "m",
           "lower spring deflection at solid length (inf = no limit; hardware variant 0.05 m)")
        .Above(0)
        .AtMost(std::numeric_limits<double>::infinity());
    s.Real(&P::u_max, "u_max", "N", "peak actuator force |u| <= u_max").Above(0);
    s.Real(&P::u_cont, "u_cont", "N", "continuous force rating (reported)").Above(0);
    s.Real(&P::k_m, "k_m", "N/sqrt(W)", "motor constant: electrical power u y' + u^2 / k_m^2")
        .Above(0);
    s.Count(&P::springs, "springs",
            "1 = single spring (series only; k_p ignored (0), c_p_single replaces c_p), 2 = double")
        .AtLeast(1)
        .AtMost(2);
    s.Real(&P::pd_kp, "pd_kp", "N/m", "PD on y about the playback reference: P gain").AtLeast(0);
    s.Real(&P::pd_kd, "pd_kd", "N s/m", "PD on y: D gain").AtLeast(0);
    s.Flag(&P::flight_latch, "flight_latch",
           "1: the stop holds the mover both ways in flight (paper's D1); 0: D1 -> D2 at zero stop "
           "force");
    s.Flag(&P::mover_locked, "mover_locked",
           "1: mover held to the body all hop (D1 <-> D4; passive single-spring robot)");
    s.Derive([](P& p, const ParamSet& v, const std::string&) {
      if (p.springs == 1) {
        p.k_p = 0.0;
        p.c_p = v.Get("c_p_single");
      }
    });
    return s;
  }();
  return b;
}

MovingMass::MovingMass(const MovingMassParams& p) : p_(p) {
  const double m0 = p.m_0();
  M_ << m0, -p.m_m, p.m_f, -p.m_m, p.m_m, 0.0, p.m_f, 0.0, p.m_f;  // eq. (1)
  const Mat3 Minv = M_.inverse();
  const Mat3 K = Vec3(0.0, p.k_p, p.k_s).asDiagonal();
  const Mat3 C = Vec3(p.c_b, p.c_p, p.c_s).asDiagonal();
  const Vec3 G(m0 * p.g, -p.m_m * p.g, p.m_f * p.g);
  const Vec3 B(0.0, 1.0, 0.0);
  Eigen::Matrix<double, 3, 6> KC;
  KC << K, C;
  for (int d = 0; d < kNumDomains; ++d) {
    DomainDyn& dd = dyn_[d];
    dd.has_stop = (d == kD1 || d == kD4);
    dd.has_ground = (d == kD3 || d == kD4);
    const int k = int(dd.has_stop) + int(dd.has_ground);
    Eigen::MatrixXd J(k, 3);
    int r = 0;
    if (dd.has_stop) J.row(r++) << 0, 1, 0;    // eq. (5): J1, first row of J4
    if (dd.has_ground) J.row(r++) << 1, 0, 1;  // J3, second row of J4
    Mat3 P = Mat3::Identity();
    Eigen::MatrixXd Sinv_JMinv(k, 3);
    if (k > 0) {
      const Eigen::MatrixXd S = J * Minv * J.transpose();
      Sinv_JMinv = S.inverse() * J * Minv;
      P -= Minv * J.transpose() * S.inverse() * J;  // eq. (7): Delta = I - M^-1 J^T S^-1 J
    }
    const Mat3 PMinv = P * Minv;
    dd.A.setZero();
    dd.A.block<3, 3>(0, 3).setIdentity();
    dd.A.block<3, 6>(3, 0) = -PMinv * KC;
    dd.b.setZero();
    dd.b.tail<3>() = PMinv * B;
    dd.c.setZero();
    dd.c.tail<3>() = -PMinv * G;
    dd.reset.setIdentity();
    dd.reset.block<3, 3>(3, 3) = P;
    // eq. (6) with J' = 0: F = -S^-1 J M^-1 (B u - K q - C q' - G).
    dd.s_x.setZero();
    dd.n_x.setZero();
    r = 0;
    if (dd.has_stop) {
      dd.s_x = Sinv_JMinv.row(r) * KC;
      dd.s_u = -Sinv_JMinv.row(r).dot(B);
      dd.s_0 = Sinv_JMinv.row(r).dot(G);
      ++r;
    }
    if (dd.has_ground) {
      dd.n_x = Sinv_JMinv.row(r) * KC;
      dd.n_u = -Sinv_JMinv.row(r).dot(B);
      dd.n_0 = Sinv_JMinv.row(r).dot(G);
    }
  }
}

double MovingMass::Energy(const Vec6& x) const {
  const Vec3 q = x.head<3>(), v = x.tail<3>();
  const double T = 0.5 * v.dot(M_ * v);
  const double V = p_.g * (p_.m_0() * q[0] - p_.m_m * q[1] + p_.m_f * q[2]) +
                   0.5 * p_.k_p * q[1] * q[1] + 0.5 * p_.k_s * q[2] * q[2];
  return T + V;
}

double MovingMass::GroundForce(int d, const Vec6& x, double u) const {
  const DomainDyn& dd = dyn_[d];
  return dd.has_ground ? dd.n_x.dot(x) + dd.n_u * u + dd.n_0 : 0.0;
}
double MovingMass::StopForce(int d, const Vec6& x, double u) const {
  const DomainDyn& dd = dyn_[d];
  return dd.has_stop ? dd.s_x.dot(x) + dd.s_u * u + dd.s_0 : 0.0;
}
MovingMass::Vec3 MovingMass::Accel(int d, const Vec6& x, double u) const {
  const DomainDyn& dd = dyn_[d];
  return (dd.A * x + dd.b * u + dd.c).tail<3>();
}

void Playback::Eval(double tau, double* u, double* y, double* yd) const {
  if (phases.empty()) {
    *u = *y = *yd = 0.0;
    return;
  }
  size_t p = 0;
  while (p + 1 < phases.size() && tau >= phases[p + 1].t0) ++p;
  const Phase& ph = phases[p];
  double s = ph.T > 0 ? (tau - ph.t0) / ph.T * ph.n : 0.0;
  s = std::clamp(s, 0.0, double(ph.n));
  const int k = std::min(int(s), ph.n - 1);
  const double r = s - k;
  const double la = 2.0 * (r - 0.5) * (r - 1.0), lm = -4.0 * r * (r - 1.0),
               lb = 2.0 * r * (r - 0.5);
  auto q = [&](const std::vector<double>& v) {
    return la * v[2 * k] + lm * v[2 * k + 1] + lb * v[2 * k + 2];
  };
  *u = q(ph.u);
  *y = q(ph.y);
  *yd = q(ph.yd);
}

double MovingMassSystem::Input(const State& x) const {
  if (!pb_) return 0.0;
  double u, yr, ydr;
  pb_->Eval(x[MM::kTau], &u, &yr, &ydr);
  const MovingMassParams& p = mm_.params();
  u += p.pd_kp * (yr - x[MM::kY]) + p.pd_kd * (ydr - x[MM::kYd]);
  return std::clamp(u, -p.u_max, p.u_max);
}

void MovingMassSystem::Flow(int domain, double, const State& x, State& dx) const {
  const MovingMass::DomainDyn& dd = mm_.dyn(domain);
  const MovingMass::Vec6 q = Q(x);
  const double u = Input(x);
  const MovingMass::Vec6 f = dd.A * q + dd.b * u + dd.c;
  for (int i = 0; i < 6; ++i) dx[i] = f[i];
  const MovingMassParams& p = mm_.params();
  const double zd = x[MM::kZbd], yd = x[MM::kYd], dd_ = x[MM::kDeltad];
  dx[MM::kTau] = 1.0;
  dx[MM::kWu] = u * yd;
  dx[MM::kWd] = p.c_b * zd * zd + p.c_p * yd * yd + p.c_s * dd_ * dd_;
  dx[MM::kEabs] = std::fabs(u * yd);
}

MovingMassSystem::Guard MovingMassSystem::Kind(int domain, int guard) const {
  const MovingMassParams& p = mm_.params();
  switch (domain) {
    case MM::kD1: {
      static const Guard g[] = {kTouchDown, kApex, kRelease};
      return g[guard];
    }
    case MM::kD2: {
      static const Guard g[] = {kTouchDown, kApex, kStop, kStroke};
      return g[guard];
    }
    case MM::kD3: {
      static const Guard g[] = {kLiftOff, kStop, kStroke, kSolid};
      return g[guard];
    }
    default: {
      static const Guard g[] = {kLiftOff, kSolid, kRelease};
      (void)p;
      return g[guard];
    }
  }
}

int MovingMassSystem::NumGuards(int domain) const {
  const MovingMassParams& p = mm_.params();
  switch (domain) {
    case MM::kD1:
      return (p.flight_latch || p.mover_locked) ? 2 : 3;
    case MM::kD2:
      return 4;
    case MM::kD3:
      return 4;
    default:
      return p.mover_locked ? 2 : 3;
  }
}

hybrid::GuardDirection MovingMassSystem::Direction(int domain, int guard) const {
  const Guard k = Kind(domain, guard);
  return (k == kStroke || k == kSolid) ? hybrid::GuardDirection::kRising
                                       : hybrid::GuardDirection::kFalling;
}

double MovingMassSystem::GuardValue(int domain, int guard, double, const State& x) const {
  const MovingMassParams& p = mm_.params();
  const MovingMass::Vec6 q = Q(x);
  switch (Kind(domain, guard)) {
    case kTouchDown:
      return mm_.FootHeight(q);
    case kApex:
      return x[MM::kZbd];
    case kStop:
      return x[MM::kY];
    case kRelease:
      return mm_.StopForce(domain, q, Input(x));
    case kLiftOff:
      return mm_.GroundForce(domain, q, Input(x));
    case kStroke:
      return x[MM::kY] - p.y_max;
    case kSolid:
      // No solid limit (inf, the default) is a guard that never crosses; the engine refuses a
      // non-finite guard value as a failed step.
      return std::isfinite(p.delta_solid) ? x[MM::kDelta] - p.delta_solid : -1.0;
    default:
      return 0.0;
  }
}

hybrid::Jump MovingMassSystem::OnGuard(int domain, int guard, double, State& x) const {
  const MovingMassParams& p = mm_.params();
  auto reset = [&](int next) {
    const MovingMass::Vec6 q = mm_.dyn(next).reset * Q(x);
    for (int i = 0; i < 6; ++i) x[i] = q[i];
    return hybrid::Jump::Continue(next);
  };
  switch (Kind(domain, guard)) {
    case kTouchDown: {
      x[MM::kTau] = 0.0;  // time reset of the playback at every touch-down
      if (p.mover_locked) return reset(MM::kD4);
      if (domain == MM::kD1) {
        // The stop releases at once unless the force pulls the mover onto it.
        State xt = x;
        const MovingMass::Vec6 q = mm_.dyn(MM::kD3).reset * Q(x);
        for (int i = 0; i < 6; ++i) xt[i] = q[i];
        if (mm_.Accel(MM::kD3, q, Input(xt))[1] < 0.0) return reset(MM::kD4);
      }
      return reset(MM::kD3);
    }
    case kApex:
      return hybrid::Jump::Stop(Outcome::kSectionReached);
    case kStop:
      return reset(domain == MM::kD2 ? MM::kD1 : MM::kD4);
    case kRelease:
      return hybrid::Jump::Continue(domain == MM::kD1 ? MM::kD2 : MM::kD3);
    case kLiftOff:
      return hybrid::Jump::Continue(domain == MM::kD3 ? MM::kD2 : MM::kD1);
    case kStroke:
      return hybrid::Jump::Stop(Outcome::kActuatorLimit);
    case kSolid:
      return hybrid::Jump::Stop(Outcome::kBottomedOut);
    default:
      return hybrid::Jump::Stop(Outcome::kInternalError);
  }
}

MovingMassModel::MovingMassModel(const MovingMassParams& p, const hybrid::IntegratorOptions& opt,
                                 std::shared_ptr<const Playback> pb)
    : p_(p), opt_(opt), mm_(p), pb_(std::move(pb)) {}

const ModelInfo& MovingMassModel::Describe() {
  static const ModelInfo i = {
      "moving_mass",
      "1-D moving-mass hopper, single or double spring (Ambrose & Ames, sec. II)",
      {{"z_b", "m", "body height at apex"},
       {"y", "m", "parallel-spring deflection at apex (0 = mover on its stop)"},
       {"ydot", "m/s", "y' at apex"},
       {"delta", "m", "series-spring deflection at apex"},
       {"deltadot", "m/s", "delta' at apex"}},
      {},
      {
          {"td_zbdot", "m/s", "body velocity at touch-down"},
          {"act_work", "J", "actuator work int u y'"},
          {"e_mech", "J", "int |u y'| (eq. 9)"},
          {"viscous_loss", "J", "viscous damping loss"},
          {"impact_loss", "J", "loss in the plastic impacts"},
          {"f_max", "N", "max |u|"},
          {"apex_clearance", "m", "foot height at the next apex"},
      },
      unsigned(StandardOutput::kStepTime) | unsigned(StandardOutput::kTdTime) |
          unsigned(StandardOutput::kStanceTime),
      {},
  };
  return i;
}

std::unique_ptr<MovingMassModel> MovingMassModel::With(std::shared_ptr<const Playback> pb) const {
  return std::make_unique<MovingMassModel>(p_, opt_, std::move(pb));
}
std::unique_ptr<MovingMassModel> MovingMassModel::WithParams(const MovingMassParams& p) const {
  return std::make_unique<MovingMassModel>(p, opt_, pb_);
}

int MovingMassModel::ApexDomain() const {
  // Without the latch the stop carries no force at apex and would have to pull as the body
  // starts to fall (its damping c_b slows it), so the mover is free from the apex on: D2. (The
  // engine's release guard cannot see this: it starts at zero.)
  if (p_.mover_locked || (p_.springs == 2 && p_.flight_latch)) return MovingMass::kD1;
  return MovingMass::kD2;
}

MovingMass::State MovingMassModel::ApexState(const Vec& s) const {
  MovingMass::State x{};
  const bool on_stop = ApexDomain() == MovingMass::kD1;
  x[MM::kZb] = s[kSZb];
  x[MM::kY] = on_stop ? (p_.mover_locked ? s[kSY] : 0.0) : s[kSY];
  x[MM::kYd] = on_stop ? 0.0 : s[kSYd];
  x[MM::kDelta] = s[kSDelta];
  x[MM::kDeltad] = s[kSDeltad];
  x[MM::kTau] = pb_ ? pb_->tau_apex : 0.0;
  return x;
}

Vec MovingMassModel::Section(const MovingMass::State& x) const {
  Vec s(5);
  s << x[MM::kZb], x[MM::kY], x[MM::kYd], x[MM::kDelta], x[MM::kDeltad];
  return s;
}

namespace {
struct HopObserver {
  const MovingMassSystem& sys;
  Trajectory* traj;
  double t0;
  double f_max = 0.0;
  double t_td = kNaN, v_td = kNaN, t_lo = kNaN;
  void Record(int domain, double t, const MovingMass::State& x) {
    const double u = sys.Input(x);
    f_max = std::max(f_max, std::fabs(u));
    if (traj) {
      traj->t.push_back(t - t0);
      traj->x.push_back({x[0], x[1], x[2], x[3], x[4], x[5], u});
      traj->domain.push_back(domain + 1);  // 1..4 = D1..D4
    }
  }
  void Step(int domain, double t, const MovingMass::State& x) { Record(domain, t, x); }
  void Event(int domain, int guard, double t, const MovingMass::State& x) {
    const auto k = sys.Kind(domain, guard);
    if (k == MovingMassSystem::kTouchDown && std::isnan(t_td)) {
      t_td = t - t0;
      v_td = x[MovingMass::kZbd];
    } else if (k == MovingMassSystem::kLiftOff && std::isnan(t_lo)) {
      t_lo = t - t0;
    }
  }
};
}  // namespace

MapResult MovingMassModel::Map(const Vec& s, const Vec&, Trajectory* traj) const {
  MapResult r;
  r.extras.assign(kNumExtras, kNaN);
  for (int i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s[i])) {
      r.status = Status::Fail(Outcome::kNonFinite, "non-finite apex state");
      return r;
    }
  }
  const MovingMass::State x0 = ApexState(s);
  const int d0 = ApexDomain();
  if (mm_.FootHeight(MovingMassSystem::Q(x0)) <= 0.0) {
    r.status = Status::Fail(Outcome::kNoTouchdown, "foot not above the ground at apex");
    return r;
  }
  if (d0 == MovingMass::kD2 && (x0[MM::kY] < 0.0 || x0[MM::kY] > p_.y_max)) {
    r.status = Status::Fail(Outcome::kActuatorLimit, "mover outside its stroke at apex");
    return r;
  }
  if (traj) traj->names = {"z_b", "y", "delta", "zbdot", "ydot", "deltadot", "u"};
  const MovingMassSystem sys(mm_, pb_.get());
  HopObserver obs{sys, traj, 0.0};
  obs.Record(d0, 0.0, x0);
  // Engine time runs from the apex; the playback clock is the state's tau.
  const auto sim = hybrid::Simulate(sys, d0, 0.0, x0, opt_, obs);
  r.rhs_evals = sim.rhs_evals;
  if (sim.outcome != Outcome::kSectionReached) {
    r.status = Status::Fail(sim.outcome, "hop ended before the next apex");
    return r;
  }
  if (std::isnan(obs.t_td)) {
    r.status = Status::Fail(Outcome::kNoTouchdown, "apex reached without touching down");
    return r;
  }
  const MovingMass::Vec6 q0 = MovingMassSystem::Q(x0), q1 = MovingMassSystem::Q(sim.x);
  r.next = Section(sim.x);
  r.td_time = obs.t_td;
  r.extras[kTdVel] = obs.v_td;
  r.stance_time = obs.t_lo - obs.t_td;
  r.step_time = sim.t;
  r.extras[kActWork] = sim.x[MM::kWu];
  r.extras[kEMech] = sim.x[MM::kEabs];
  r.extras[kViscousLoss] = sim.x[MM::kWd];
  r.extras[kImpactLoss] = mm_.Energy(q0) + sim.x[MM::kWu] - sim.x[MM::kWd] - mm_.Energy(q1);
  r.extras[kFMax] = obs.f_max;
  r.extras[kApexClearance] = mm_.FootHeight(q1);
  r.status = Status::Ok();
  return r;
}

}  // namespace hopstab::models
