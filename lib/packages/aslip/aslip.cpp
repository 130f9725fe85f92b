#include "packages/aslip/aslip.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/errors.hpp"
#include "hybrid/bracket_root.hpp"
#include "packages/aslip/aslip_approx.hpp"

namespace hopstab::models {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

const ParamSpecBinder<AslipParams>& AslipParams::Spec() {
  using P = AslipParams;
  static const ParamSpecBinder<P> b = [] {
    ParamSpecBinder<P> s;
    s.Real(&P::mass, "mass", "kg", "point mass M (Table I)").Above(0);
    s.Real(&P::l0, "l0", "m", "leg rest length l0 = l_act0 + l_k0").Above(0);
    s.Real(&P::l_k0, "l_k0", "m", "spring rest length l_k,0 (Table I)").Above(0);
    s.Real(&P::l_k_min, "l_k_min", "m",
           "spring stop: the spring may not get shorter (Table I; reaching it fails the jump)")
        .AtLeast(0);
    s.Real(&P::g, "g", "m/s^2", "gravitational acceleration").Above(0);
    s.Derived("gamma", "1", "relative stiffness k l0 / (M g), eq. (12)").Above(0).OrElse("k");
    s.Real(&P::k, "k", "N/m", "spring stiffness").Above(0).OrElse("gamma");
    s.Real(&P::theta_td, "theta_td", "rad",
           "nominal touch-down angle from the +x axis (> 90 deg: foot ahead), Fig. 5: 103 deg")
        .Above(0)
        .Below(kPi);
    s.Real(&P::l_c1, "l_c1", "m",
           "nominal actuator target while the leg shortens (> 0 compresses the spring)");
    s.Real(&P::l_c2, "l_c2", "m", "nominal actuator target while the leg lengthens");
    s.Real(&P::v_c, "v_c", "m/s", "speed of the l_c element (Table I)").Above(0);
    s.Real(&P::l_act_max, "l_act_max", "m",
           "actuator displacement limit |l_act| (Table I); inf = unlimited")
        .Above(0)
        .AtMost(kInf);
    s.Real(&P::v_act_max, "v_act_max", "m/s",
           "actuator speed limit |v_act| (Table I); inf = unlimited")
        .Above(0)
        .AtMost(kInf);
    s.Real(&P::l_c_max, "l_c_max", "m", "bound on |l_c1|, |l_c2| (Table I)")
        .AtLeast(0)
        .AtMost(kInf);
    s.Choice(&P::approximate, "stance", {"numerical", "approximate"},
             "stance map: numerical integration or the closed-form approximation of sec. III-A");
    s.Derived("feedback", "",
              "pfl: l_act = l_nl + l_c (eq. (4)); none: l_act = l_c (passive SLIP when l_c = 0)")
        .Default(0)
        .Choices({"pfl", "none"});
    s.Choice(&P::td_tension, "td_tension", {"fail", "allow"},
             "fail: a spring that would pull at touch-down (l_nl,TD < 0) fails the jump; allow: "
             "integrate eq. (3) as it stands");
    s.Real(&P::approx_time_tol, "approx_time_tol", "s",
           "approximate map: take-off time bracket width at which the root search stops")
        .Above(0);
    s.Count(&P::approx_max_iter, "approx_max_iter",
            "approximate map: iteration cap of the take-off root search")
        .AtLeast(1)
        .AtMost(1e6);
    s.Choice(&P::approx_angle, "approx_angle", {"first_order", "linear"},
             "approximate map's leg angle: first_order = the paper's Mathieu expansion (eqs. "
             "(9)-(10)); linear = eq. (8) integrated as it stands (RK4) on the exact leg "
             "solution, without the first-order truncation");
    s.Count(&P::approx_angle_steps, "approx_angle_steps",
            "approximate map, approx_angle = linear: RK4 steps per stance segment")
        .AtLeast(1)
        .AtMost(aslip_approx::AngleSegment::kMaxSteps);
    s.Derive([](P& p, const ParamSet& v, const std::string& file) {
      if (!v.IsExplicit("k")) p.k = v.Get("gamma") * p.mass * p.g / p.l0;
      p.pfl = v.Get("feedback") == 0.0;
      if (p.l_k0 >= p.l0) throw ConfigError(file, "model.l_k0", "must be < l0");
      if (p.l_k_min >= p.l_k0) throw ConfigError(file, "model.l_k_min", "must be < l_k0");
    });
    return s;
  }();
  return b;
}

// ---------------------------------------------------------------------------------------
// Stance system

AslipStance::AslipStance(const AslipParams& p, double l_c1, double l_c2)
    : p_(p),
      l_c1_(l_c1),
      l_c2_(l_c2),
      inv_w2_(p.mass / p.k),
      w2_(p.k / p.mass),
      inv_m_(1.0 / p.mass),
      inv_mgl0_(1.0 / (p.mass * p.g * p.l0)) {}

constexpr AslipStance::GuardList AslipStance::kGuardList = AslipStance::MakeGuardList();

const AslipStance::Eval& AslipStance::EvaluateCached(int d, double t, const State& x) const {
  // Bitwise key comparison (a -0.0 / 0.0 or NaN mismatch only costs a recomputation).
  if (d != cache_d_ || std::memcmp(&t, &cache_t_, sizeof t) != 0 ||
      std::memcmp(x.data(), cache_x_.data(), sizeof(State)) != 0) {
    cache_e_ = Evaluate(d, x);
    cache_d_ = d;
    cache_t_ = t;
    cache_x_ = x;
  }
  return cache_e_;
}

void AslipStance::AllGuards(int d, const Eval& e, const State& x, double* all) const {
  // Computed without branching on the guard (the per-domain lists pick the ones that apply;
  // an unlisted entry may be meaningless in d, e.g. kLcArrive while l_c rests).
  const Mode m = ModeOf(d);
  const double tg = Target(Phase(d));
  all[kTakeOff] = e.force;
  all[kFell] = x[kY];
  all[kBackwards] = x[kXd];
  all[kBottom] = p_.l_k0 + e.l - p_.l0 - e.l_act - p_.l_k_min;
  all[kPhase] = e.ld;
  all[kLcArrive] = Motion(d) == 1 ? x[kLc] - tg : tg - x[kLc];
  // Tracking and the position limits compare the command; a rate limit the actual length.
  all[kUpper] = (m == kRateUp ? x[kLact] : e.l_cmd) - p_.l_act_max;
  all[kLower] = -(m == kRateDown ? x[kLact] : e.l_cmd) - p_.l_act_max;
  all[kRateP] = m == kTrack ? e.v_cmd - p_.v_act_max : e.l_cmd - x[kLact];
  all[kRateN] = m == kTrack ? -e.v_cmd - p_.v_act_max : x[kLact] - e.l_cmd;
}

double AslipStance::GuardValue(int d, int i, double t, const State& x) const {
  const Guard g = GlobalGuard(d, i);
  double all[kNumGuards];
  // The guards that need no kinematics skip the evaluation (root finding asks one guard).
  if (g == kFell || g == kBackwards || g == kLcArrive || (g == kUpper && ModeOf(d) == kRateUp) ||
      (g == kLower && ModeOf(d) == kRateDown)) {
    static const Eval kNone{};
    AllGuards(d, kNone, x, all);
  } else {
    AllGuards(d, EvaluateCached(d, t, x), x, all);
  }
  return all[g];
}

void AslipStance::GuardValues(int d, double t, const State& x, double* v) const {
  double all[kNumGuards];
  AllGuards(d, EvaluateCached(d, t, x), x, all);  // the cache also serves the observer
  const int n = kGuardList.n[d];
  for (int i = 0; i < n; ++i) v[i] = all[kGuardList.g[d][i]];
}

void AslipStance::SyncLact(int d, State& x) const {
  const Mode m = ModeOf(d);
  if (m == kTrack || m == kPosHigh || m == kPosLow) x[kLact] = Evaluate(d, x).l_act;
}

int AslipStance::EnterTracking(int phase, int motion, State& x) const {
  const int d = Domain(phase, motion, kTrack);
  const Eval e = Evaluate(d, x);
  if (e.l_cmd >= p_.l_act_max) {
    x[kLact] = p_.l_act_max;
    return Domain(phase, motion, kPosHigh);
  }
  if (e.l_cmd <= -p_.l_act_max) {
    x[kLact] = -p_.l_act_max;
    return Domain(phase, motion, kPosLow);
  }
  x[kLact] = e.l_cmd;
  if (e.v_cmd > p_.v_act_max) return Domain(phase, motion, kRateUp);
  if (e.v_cmd < -p_.v_act_max) return Domain(phase, motion, kRateDown);
  return d;
}

int AslipStance::RateOrTrack(int phase, int motion, State& x) const {
  const int d = Domain(phase, motion, kTrack);
  const Eval e = Evaluate(d, x);
  if (e.v_cmd > p_.v_act_max) return Domain(phase, motion, kRateUp);
  if (e.v_cmd < -p_.v_act_max) return Domain(phase, motion, kRateDown);
  return d;
}

hybrid::Jump AslipStance::OnGuard(int d, int i, double, State& x) const {
  const Guard g = GlobalGuard(d, i);
  const int phase = Phase(d), motion = Motion(d);
  const Mode m = ModeOf(d);
  SyncLact(d, x);
  switch (g) {
    case kTakeOff:
      return hybrid::Jump::Stop(Outcome::kSectionReached);
    case kFell:
      return hybrid::Jump::Stop(Outcome::kFell);
    case kBackwards:
      return hybrid::Jump::Stop(Outcome::kWentBackwards);
    case kBottom:
      return hybrid::Jump::Stop(Outcome::kBottomedOut);
    case kPhase: {
      const int mo = MotionToward(x[kLc], l_c2_);
      if (m == kTrack) return hybrid::Jump::Continue(EnterTracking(1, mo, x));
      return hybrid::Jump::Continue(Domain(1, mo, m));
    }
    case kLcArrive: {
      x[kLc] = Target(phase);
      if (m == kTrack) return hybrid::Jump::Continue(EnterTracking(phase, 0, x));
      return hybrid::Jump::Continue(Domain(phase, 0, m));
    }
    case kUpper:
      x[kLact] = p_.l_act_max;
      if (m == kPosHigh) return hybrid::Jump::Continue(RateOrTrack(phase, motion, x));
      return hybrid::Jump::Continue(Domain(phase, motion, kPosHigh));
    case kLower:
      x[kLact] = -p_.l_act_max;
      if (m == kPosLow) return hybrid::Jump::Continue(RateOrTrack(phase, motion, x));
      return hybrid::Jump::Continue(Domain(phase, motion, kPosLow));
    case kRateP:
      if (m == kTrack) return hybrid::Jump::Continue(Domain(phase, motion, kRateUp));
      // Caught up: the command is reachable again.
      x[kLact] = Evaluate(Domain(phase, motion, kTrack), x).l_cmd;
      return hybrid::Jump::Continue(RateOrTrack(phase, motion, x));
    case kRateN:
      if (m == kTrack) return hybrid::Jump::Continue(Domain(phase, motion, kRateDown));
      x[kLact] = Evaluate(Domain(phase, motion, kTrack), x).l_cmd;
      return hybrid::Jump::Continue(RateOrTrack(phase, motion, x));
    default:
      return hybrid::Jump::Stop(Outcome::kInternalError);
  }
}

// ---------------------------------------------------------------------------------------
// Model

struct AslipModel::TouchDown {
  double y = 0, xd = 0, theta = 0, l_c1 = 0, l_c2 = 0;
  double t_fall = 0;
  std::array<double, 4> x{};  // [x, y, xdot, ydot] at touch-down, x from the foot
};

AslipModel::AslipModel(const AslipParams& p, const hybrid::IntegratorOptions& opt)
    : p_(p), opt_(opt) {}

const ModelInfo& AslipModel::Describe() {
  static const ModelInfo i = {
      "aslip",
      "active SLIP, two-element actuation l_act = l_nl + l_c (Piovan & Byl, sec. II-B, III)",
      {{"y", "m", "apex height"}, {"xdot", "m/s", "forward speed at apex"}},
      {{"theta_td", "rad", "touch-down leg angle"},
       {"l_c1", "m", "actuator target while the leg shortens"},
       {"l_c2", "m", "actuator target while the leg lengthens"}},
      {
          {"td_ydot", "m/s", "vertical velocity at touch-down"},
          {"l_nl_td", "m", "l_nl at touch-down (spring pre-compression)"},
          {"bottom_time", "s", "touch-down to the bottom of stance (l' = 0)"},
          {"bottom_l", "m", "leg length at the bottom of stance"},
          {"to_x", "m", "mass x from the foot at take-off"},
          {"to_y", "m", "height at take-off"},
          {"to_xdot", "m/s", "forward velocity at take-off"},
          {"to_ydot", "m/s", "vertical velocity at take-off"},
          {"theta_to", "rad", "take-off leg angle"},
          {"l_act_to", "m", "actuator length at take-off"},
          {"delta_energy", "J", "apex energy change E_a,next - E_a (eq. (11))"},
          {"actuator_work", "J", "actuator work incl. the touch-down pre-compression"},
          {"max_l_act", "m", "max |l_act| over stance"},
          {"max_v_act", "m/s", "max |v_act| over stance"},
          {"max_l_nl", "m", "max |l_nl| over stance"},
          {"max_v_nl", "m/s", "max |v_nl| over stance"},
          {"min_l_k", "m", "minimum spring length over stance"},
          {"saturated", "1", "1 if an actuator limit was hit"},
          {"sat_events", "1", "number of entries into a saturation"},
      },
      unsigned(StandardOutput::kStepTime) | unsigned(StandardOutput::kTdTime) |
          unsigned(StandardOutput::kStanceTime) | unsigned(StandardOutput::kStepLength),
      Capability::kApproximateStanceMap | Capability::kFootPlacement,
  };
  return i;
}

void AslipModel::DefaultInputBounds(Vec* lower, Vec* upper) const {
  lower->resize(3);
  upper->resize(3);
  *lower << 85.0 * kPi / 180.0, -p_.l_c_max, -p_.l_c_max;
  *upper << 170.0 * kPi / 180.0, p_.l_c_max, p_.l_c_max;
}

Vec AslipModel::NominalInput() const {
  Vec u(3);
  u << p_.theta_td, p_.l_c1, p_.l_c2;
  return u;
}

std::vector<Vec> AslipModel::NeutralLeftVectors(const Vec& s, const Vec& u) const {
  // Energy is conserved only with the actuator idle (feedback none, l_c1 = l_c2 = 0).
  if (p_.pfl || u[kLc1] != 0.0 || u[kLc2] != 0.0) return {};
  Vec w(2);
  w << p_.g, s[kXdot];
  return {w};
}

MapResult AslipModel::Map(const Vec& s, const Vec& u, Trajectory* traj) const {
  return p_.approximate ? MapApproximate(s, u) : MapNumerical(s, u, traj);
}

bool AslipModel::Prepare(const Vec& s, const Vec& u, MapResult& r, TouchDown& td) const {
  r.extras.assign(kNumExtras, kNaN);
  td.y = s[kY];
  td.xd = s[kXdot];
  td.theta = u[kThetaTd];
  td.l_c1 = u[kLc1];
  td.l_c2 = u[kLc2];
  const double g = p_.g;
  if (!std::isfinite(td.y) || !std::isfinite(td.xd) || !std::isfinite(td.theta) ||
      !std::isfinite(td.l_c1) || !std::isfinite(td.l_c2)) {
    r.status = Status::Fail(Outcome::kNonFinite, "non-finite apex state or input");
    return false;
  }
  if (std::fabs(td.l_c1) > p_.l_c_max || std::fabs(td.l_c2) > p_.l_c_max) {
    r.status = Status::Fail(Outcome::kInvalidPoint, "|l_c1| or |l_c2| above l_c_max");
    return false;
  }
  if (td.xd <= 0) {
    r.status = Status::Fail(Outcome::kWentBackwards, "non-positive forward speed at apex");
    return false;
  }
  const double y_td = p_.l0 * std::sin(td.theta);
  if (td.y <= y_td) {
    r.status = Status::Fail(Outcome::kNoTouchdown, "apex below touch-down height");
    return false;
  }
  td.t_fall = std::sqrt(2.0 * (td.y - y_td) / g);
  td.x = {p_.l0 * std::cos(td.theta), y_td, td.xd, -g * td.t_fall};
  r.td_time = td.t_fall;
  r.extras[kTdYdot] = td.x[3];
  if (td.x[0] * td.x[2] + td.x[1] * td.x[3] >= 0.0) {
    r.status = Status::Fail(Outcome::kNoApex, "leg lengthens at touch-down");
    return false;
  }
  return true;
}

void AslipModel::Finish(const TouchDown& td, double t_stance, const std::array<double, 4>& xt,
                        double work, MapResult& r) const {
  const double g = p_.g;
  r.stance_time = t_stance;
  r.extras[kToX] = xt[0];
  r.extras[kToY] = xt[1];
  r.extras[kToXdot] = xt[2];
  r.extras[kToYdot] = xt[3];
  r.extras[kThetaTo] = std::atan2(xt[1], xt[0]);
  if (xt[2] <= 0.0) {
    r.status = Status::Fail(Outcome::kWentBackwards, "take-off moving backwards");
    return;
  }
  if (xt[3] <= 0.0) {
    r.status = Status::Fail(Outcome::kNoApex, "take-off moving down");
    return;
  }
  const double t_rise = xt[3] / g;
  r.next = Vec(2);
  r.next[kY] = xt[1] + 0.5 * xt[3] * xt[3] / g;
  r.next[kXdot] = xt[2];
  r.step_time = td.t_fall + t_stance + t_rise;
  r.step_length = (xt[0] + xt[2] * t_rise) - (td.x[0] - td.xd * td.t_fall);
  r.extras[kDeltaEnergy] = ApexEnergy(r.next[kY], r.next[kXdot]) - ApexEnergy(td.y, td.xd);
  r.extras[kActuatorWork] = work;
  if (r.next[kY] < p_.l0) {
    r.status = Status::Fail(Outcome::kApexTooLow, "next apex below l0: no room to swing");
    return;
  }
  r.status = Status::Ok();
}

namespace {
// Watches the stance: actuator extremes, saturation entries, the bottom, the trajectory.
struct StanceObserver {
  const AslipStance* sys;
  Trajectory* traj;
  double t_offset;
  double max_l_act = 0, max_v_act = 0, max_l_nl = 0, max_v_nl = 0, min_l_k = kInf;
  double t_bottom = kNaN, l_bottom = kNaN;
  int last_mode = 0;
  int sat_events = 0;
  void Look(int d, double t, const AslipStance::State& x) {
    const AslipStance::Eval& e = sys->EvaluateCached(d, t, x);
    max_l_act = std::max(max_l_act, std::fabs(e.l_act));
    max_v_act = std::max(max_v_act, std::fabs(e.v_act));
    max_l_nl = std::max(max_l_nl, std::fabs(e.l_nl));
    max_v_nl = std::max(max_v_nl, std::fabs(e.v_nl));
    const AslipParams& p = sys->params();
    min_l_k = std::min(min_l_k, p.l_k0 + e.l - p.l0 - e.l_act);
    const int mode = AslipStance::ModeOf(d);
    if (mode != AslipStance::kTrack && last_mode == AslipStance::kTrack) ++sat_events;
    last_mode = mode;
  }
  void Step(int d, double t, const AslipStance::State& x) {
    Look(d, t, x);
    if (traj) {
      traj->t.push_back(t + t_offset);
      const AslipParams& p = sys->params();
      traj->x.push_back(
          {x[0], x[1], x[2], x[3], sys->Evaluate(d, x).l_act, x[5], x[6] * p.mass * p.g * p.l0});
      traj->domain.push_back(d + 1);
    }
  }
  void Event(int d, int g, double t, const AslipStance::State& x) {
    if (AslipStance::GlobalGuard(d, g) == AslipStance::kPhase) {
      t_bottom = t;
      l_bottom = std::hypot(x[0], x[1]);
    }
  }
};
}  // namespace

MapResult AslipModel::MapNumerical(const Vec& s, const Vec& u, Trajectory* traj) const {
  MapResult r;
  TouchDown td;
  if (!Prepare(s, u, r, td)) return r;
  const AslipStance stance(p_, td.l_c1, td.l_c2);
  AslipStance::State x0 = {td.x[0], td.x[1], td.x[2], td.x[3], 0.0, 0.0, 0.0};
  const int d0 = stance.EnterTracking(0, AslipStance::MotionToward(0.0, td.l_c1), x0);
  const AslipStance::Eval e0 = stance.Evaluate(d0, x0);
  r.extras[kLnlTd] = e0.l_nl;
  if (e0.force < 0.0 && !p_.td_tension) {
    r.status =
        Status::Fail(Outcome::kActuatorLimit, "spring would pull at touch-down (l_act,TD < 0)");
    return r;
  }
  // The pre-compression is actuator work done in flight (see the header).
  const double w_pre = 0.5 * p_.k * e0.l_act * e0.l_act;
  if (traj) {
    traj->names = {"x_foot", "y", "xdot", "ydot", "l_act", "l_c", "work"};
    traj->t.push_back(0.0);
    traj->x.push_back({td.x[0] - td.xd * td.t_fall, td.y, td.xd, 0.0, e0.l_act, 0.0, 0.0});
    traj->domain.push_back(0);
  }
  StanceObserver obs{&stance, traj, td.t_fall};
  obs.last_mode = AslipStance::kTrack;
  obs.Look(d0, 0.0, x0);
  const hybrid::SimResult<AslipStance::kDim> sim = hybrid::Simulate(stance, d0, 0.0, x0, opt_, obs);
  r.rhs_evals = sim.rhs_evals;
  r.extras[kBottomTime] = obs.t_bottom;
  r.extras[kBottomL] = obs.l_bottom;
  r.extras[kMaxLact] = obs.max_l_act;
  r.extras[kMaxVact] = obs.max_v_act;
  r.extras[kMaxLnl] = obs.max_l_nl;
  r.extras[kMaxVnl] = obs.max_v_nl;
  r.extras[kMinLk] = obs.min_l_k;
  r.extras[kSatEvents] = obs.sat_events;
  r.extras[kSaturated] = obs.sat_events > 0 ? 1.0 : 0.0;
  r.extras[kLactTo] = sim.x[AslipStance::kLact];
  if (sim.outcome != Outcome::kSectionReached) {
    r.status = Status::Fail(sim.outcome, "stance ended before take-off");
    return r;
  }
  const double mgl0 = p_.mass * p_.g * p_.l0;
  Finish(td, sim.t, {sim.x[0], sim.x[1], sim.x[2], sim.x[3]},
         sim.x[AslipStance::kWork] * mgl0 + w_pre, r);
  if (traj && r.status.ok()) {
    const double t_rise = sim.x[3] / p_.g;
    traj->t.push_back(r.step_time);
    traj->x.push_back({sim.x[0] + sim.x[2] * t_rise, r.next[kY], sim.x[2], 0.0,
                       sim.x[AslipStance::kLact], sim.x[AslipStance::kLc],
                       sim.x[AslipStance::kWork] * mgl0});
    traj->domain.push_back(AslipStance::Domain(2, 0, AslipStance::kTrack) + 1);
  }
  return r;
}

// ---------------------------------------------------------------------------------------
// Approximate map (closed forms, models/aslip_approx.hpp)

namespace {
struct ApproxState {
  double l, ld, u, ud;  // leg length, rate, u = l alpha, u'
};
}  // namespace

MapResult AslipModel::MapApproximate(const Vec& s, const Vec& u_in) const {
  using aslip_approx::AngleSegment;
  using aslip_approx::LegSegment;
  MapResult r;
  TouchDown td;
  if (!Prepare(s, u_in, r, td)) return r;
  const double g = p_.g, l0 = p_.l0;
  const double w2 = p_.k / p_.mass, w = std::sqrt(w2);
  const double thd0 = (td.x[0] * td.x[3] - td.x[1] * td.x[2]) / (l0 * l0);
  const double ld0 = (td.x[0] * td.x[2] + td.x[1] * td.x[3]) / l0;
  const double alpha0 = td.theta - 0.5 * kPi;
  const double nl_td = (g * std::sin(td.theta) - l0 * thd0 * thd0) / w2;
  // Leg-length offset: 0 with the cancellation; the frozen nonlinear term without it.
  const double frozen = p_.pfl ? 0.0 : nl_td;
  r.extras[kLnlTd] = p_.pfl ? nl_td : 0.0;

  double max_l_act = 0, max_v_act = 0, max_l_nl = 0, max_v_nl = 0, min_l_k = kInf;
  bool sat = false;
  // Actuator command and spring force per unit mass at a point (approximate angle).
  auto look = [&](const ApproxState& q, double l_c, double v_c, double* f_over_m) {
    const double a = q.u / q.l, ad = (q.ud - q.ld * a) / q.l;
    double l_nl = 0, v_nl = 0;
    if (p_.pfl) {
      l_nl = (g * std::cos(a) - q.l * ad * ad) / w2;
      v_nl = 3.0 * ad * (-g * std::sin(a) + q.ld * ad) / w2;
    }
    const double l_act = l_nl + l_c, v_act = v_nl + v_c;
    if (std::fabs(l_act) > p_.l_act_max || std::fabs(v_act) > p_.v_act_max) sat = true;
    max_l_act = std::max(max_l_act, std::fabs(l_act));
    max_v_act = std::max(max_v_act, std::fabs(v_act));
    max_l_nl = std::max(max_l_nl, std::fabs(l_nl));
    max_v_nl = std::max(max_v_nl, std::fabs(v_nl));
    min_l_k = std::min(min_l_k, p_.l_k0 + q.l - l0 - l_act);
    if (f_over_m) *f_over_m = w2 * (l0 + l_act - q.l);
    return l_act;
  };
  auto speed = [this](double from, double to) {
    return to > from ? p_.v_c : (to < from ? -p_.v_c : 0.0);
  };
  auto finish_extras = [&]() {
    r.extras[kMaxLact] = max_l_act;
    r.extras[kMaxVact] = max_v_act;
    r.extras[kMaxLnl] = max_l_nl;
    r.extras[kMaxVnl] = max_v_nl;
    r.extras[kMinLk] = min_l_k;
    r.extras[kSaturated] = sat ? 1.0 : 0.0;
  };

  ApproxState q{l0, ld0, l0 * alpha0, ld0 * alpha0 + l0 * thd0};
  double f0 = 0;
  const double l_act0 = look(q, 0.0, speed(0.0, td.l_c1), &f0);
  if (f0 < 0.0 && !p_.td_tension) {
    finish_extras();
    r.status =
        Status::Fail(Outcome::kActuatorLimit, "spring would pull at touch-down (l_act,TD < 0)");
    return r;
  }
  (void)l_act0;  // the actuator work is not part of the approximation (extra left NaN)

  // The angle over one segment from the current (u, u'): rb is the frozen R of the paper's
  // expansion, tau_end the segment's length (the linear solution's mesh).
  const aslip_approx::AngleOrder order = p_.approx_angle == 1
                                             ? aslip_approx::AngleOrder::kLinear
                                             : aslip_approx::AngleOrder::kFirstOrder;
  auto angle = [&](const LegSegment& leg, double rb, double tau_end) {
    return AngleSegment(leg, q.u, q.ud, rb, g, order, tau_end, p_.approx_angle_steps);
  };

  // Compression: transition toward l_c1 (if any), then settled, until l' = 0.
  double t = 0.0, l_c = 0.0;
  auto advance = [&](const LegSegment& leg, const AngleSegment& ang, double tau) {
    q.l = leg.L(tau);
    q.ld = leg.Ld(tau);
    ang.Eval(tau, q.u, q.ud);
    l_c += leg.v * tau;
    t += tau;
  };
  bool bottom = false;
  {
    const double v = speed(0.0, td.l_c1);
    if (v != 0.0) {
      const double t_tgt = std::fabs(td.l_c1) / p_.v_c;
      const LegSegment leg = LegSegment::From(q.l, q.ld, l0 + l_c + frozen, v, w);
      const double tb = leg.FirstLdZero(true);
      const double tau = (tb > 0.0 && tb <= t_tgt) ? tb : t_tgt;
      const AngleSegment ang = angle(leg, leg.r0 + 0.5 * v * tau, tau);
      advance(leg, ang, tau);
      if (tau == tb) {
        bottom = true;
      } else {
        l_c = td.l_c1;
        look(q, l_c, 0.0, nullptr);
      }
    }
    if (!bottom) {
      const LegSegment leg = LegSegment::From(q.l, q.ld, l0 + l_c + frozen, 0.0, w);
      const double tb = leg.FirstLdZero(true);
      if (tb <= 0.0) {
        finish_extras();
        r.status = Status::Fail(Outcome::kBottomedOut, "approximate leg never stops shortening");
        return r;
      }
      const AngleSegment ang = angle(leg, leg.r0, tb);
      advance(leg, ang, tb);
    }
  }
  r.extras[kBottomTime] = t;
  r.extras[kBottomL] = q.l;
  q.ld = 0.0;  // exactly the bottom
  look(q, l_c, speed(l_c, td.l_c2), nullptr);
  if (min_l_k < p_.l_k_min) {
    finish_extras();
    r.status = Status::Fail(Outcome::kBottomedOut, "spring reaches l_k_min");
    return r;
  }

  // Extension: transition toward l_c2 (if any), then settled; take-off where F = 0.
  const double tol = p_.approx_time_tol;
  const int max_iter = p_.approx_max_iter;
  // Finds take-off in a segment on (0, tau_hi]; returns false when F stays positive.
  auto take_off = [&](const LegSegment& leg, const AngleSegment& ang, double tau_hi,
                      double& tau_to) {
    const double c0 = l_c;
    auto f = [&](double tau) {
      ApproxState p;
      p.l = leg.L(tau);
      p.ld = leg.Ld(tau);
      ang.Eval(tau, p.u, p.ud);
      const double a = p.u / p.l, ad = (p.ud - p.ld * a) / p.l;
      const double nl = p_.pfl ? (g * std::cos(a) - p.l * ad * ad) / w2 : 0.0;
      return l0 + nl + c0 + leg.v * tau - p.l;
    };
    const double fhi = f(tau_hi);
    if (!(fhi < 0.0)) return false;
    const double flo = f(0.0);
    if (!(flo > 0.0)) {
      tau_to = 0.0;
      return true;
    }
    const auto br = hybrid::BracketRoot(f, 0.0, tau_hi, flo, fhi, tol, max_iter);
    tau_to = 0.5 * (br.first + br.second);
    return true;
  };
  double tau_to = 0.0;
  bool took_off = false;
  {
    const double v = speed(l_c, td.l_c2);
    if (v != 0.0) {
      const double t_tgt = std::fabs(td.l_c2 - l_c) / p_.v_c;
      const LegSegment leg = LegSegment::From(q.l, q.ld, l0 + l_c + frozen, v, w);
      const double t_top = leg.FirstLdZero(false);
      const double tau_hi = t_top > 0.0 ? std::min(t_tgt, t_top) : t_tgt;
      const AngleSegment ang = angle(leg, leg.r0 + 0.5 * v * tau_hi, tau_hi);
      if (take_off(leg, ang, tau_hi, tau_to)) {
        advance(leg, ang, tau_to);
        took_off = true;
      } else if (tau_hi < t_tgt) {
        finish_extras();
        r.status = Status::Fail(Outcome::kNoApex, "approximate stance never unloads");
        return r;
      } else {
        advance(leg, ang, t_tgt);
        l_c = td.l_c2;
        look(q, l_c, 0.0, nullptr);
      }
    }
    if (!took_off) {
      const LegSegment leg = LegSegment::From(q.l, q.ld, l0 + l_c + frozen, 0.0, w);
      const double t_top = leg.FirstLdZero(false);
      const AngleSegment ang = angle(leg, leg.r0, std::max(t_top, 0.0));
      if (t_top <= 0.0 || !take_off(leg, ang, t_top, tau_to)) {
        finish_extras();
        r.status = Status::Fail(Outcome::kNoApex, "approximate stance never unloads");
        return r;
      }
      advance(leg, ang, tau_to);
    }
  }
  const double l_act_to = look(q, l_c, 0.0, nullptr);
  finish_extras();
  r.extras[kLactTo] = l_act_to;
  const double alpha = q.u / q.l, alphad = (q.ud - q.ld * alpha) / q.l;
  const double th = 0.5 * kPi + alpha;
  const double c = std::cos(th), sn = std::sin(th);
  const std::array<double, 4> xt = {q.l * c, q.l * sn, q.ld * c - q.l * alphad * sn,
                                    q.ld * sn + q.l * alphad * c};
  Finish(td, t, xt, kNaN, r);
  return r;
}

}  // namespace hopstab::models
