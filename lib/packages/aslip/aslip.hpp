// Active SLIP with the two-element actuation strategy (Piovan & Byl, sec. II-B, III, IV;
// Table I). A point mass M on a massless leg made of a series actuator (length l_act) and a
// linear spring (stiffness k, rest length l_k0); l0 = l_act0 + l_k0 is the leg rest length.
//
// Section state s = [y, xdot]      apex height [m], forward speed at apex [m/s]. The forward
//                                  position is cyclic: the step length is an extra, so the
//                                  paper's apex x_{n+1} = x_n + step_length.
// Input       u = [theta_td, l_c1, l_c2]   touch-down angle [rad] (from the +x axis at the
//                                  foot to the mass, > 90 deg = foot ahead, as lib/models/
//                                  slip.hpp), actuator targets for the compression and the
//                                  extension half of stance [m] (Fig. 4). Nominal values from
//                                  the parameters theta_td, l_c1, l_c2.
// Stance state (engine): [x, y, xdot, ydot, l_act, l_c, work], x from the foot; Cartesian so
// that the flow needs no trigonometry (l = |(x, y)|, sin(theta) = y / l, ...). The actuator
// work is integrated in units of M g l0, so that its absolute tolerance means about what
// atol means for the positions (in J it would force 20 % more steps); Trajectory rows and
// extras give it in J.
//
// Sign conventions: l_act > 0 compresses the spring (eq. (3)); the spring force along the leg
// is F = k (l0 + l_act - l) >= 0 while in contact. Actuator law (sec. III-A):
//   l_act = l_nl + l_c,  l_nl = (M/k) (g sin(theta) - l thetadot^2)           (eq. (4))
//   v_nl  = d l_nl / dt = 3 thetadot (g cos(theta) + l' thetadot) / w^2   (eq. (2) used for
//           theta'', so l_act is a state feedback; w^2 = k/M).
// l_c starts at 0 at touch-down, moves at +-v_c toward l_c1 while l' < 0 and toward l_c2
// once l' >= 0 (the switch is the bottom of the stance, l' = 0 rising), and stays once it
// arrives. With feedback = none the l_nl term is dropped (l_act = l_c; l_c1 = l_c2 = 0 is the
// passive SLIP).
//
// Touch-down at y = l0 sin(theta_td) (leg length l0, as the paper's l_nl,TD formula): the
// actuator was preset in flight to l_act(0) = l_nl,TD (+ l_c(0) = 0), so the spring starts
// pre-compressed by l_nl,TD ("the spring might need to be pre-compressed"). The energy of
// that pre-compression, k l_act(0)^2 / 2, is actuator work done in flight and is counted in
// the `actuator_work` extra, so delta_energy = actuator_work (tested). A pre-extension
// (l_act(0) < 0) would pull on the ground: the jump fails (kActuatorLimit) unless
// td_tension = allow, which integrates eq. (3) as it stands (eq. (3) read literally; such
// landings are steep, theta_td >~ 140 deg, and then fail physically anyway, as the mass falls or
// goes backwards); take-off is then the first return of F to zero from above.
// Take-off: F falls to zero (l = l0 + l_act, the spring at rest).
//
// Saturation (Table I, sec. VI), exact: the actuator tracks its command until a limit is hit;
// the crossing is located by the engine and the motion continues from there with
//   |l_act| = l_act_max held (until the command comes back inside), or
//   l_act' = +-v_act_max (until l_act catches up with the command),
// whichever applies (domains below). |l_c1|, |l_c2| <= l_c_max are input bounds (outside:
// kInvalidPoint). The spring-length limit l_k >= l_k_min (l_k = l_k0 + l - l0 - l_act) is a
// mechanical stop: reaching it is a failure (kBottomedOut), not a saturation.
// A jump succeeds when xdot > 0 throughout stance (kWentBackwards otherwise), take-off moves
// up, and the next apex is at least l0 high (kApexTooLow otherwise), sec. II-A.
//
// stance = approximate replaces the integration by the closed forms of models/aslip_approx
// (exact leg length while unsaturated, approximate angle); take-off is the root of the
// approximate F (toms748 on the closed forms). With feedback = none the approximation is a
// stand-in for the paper's ref. [19] (not available to us): the nonlinear term
// g sin(theta) - l thetadot^2 is frozen at its touch-down value.
#pragma once

#include <array>
#include <cmath>

#include "hybrid/engine.hpp"
#include "models/model.hpp"
#include "models/spec.hpp"

namespace hopstab::models {

struct AslipParams {
  double mass = 80.0;     // M [kg]
  double l0 = 1.0;        // leg rest length [m]
  double l_k0 = 0.5;      // spring rest length [m]
  double l_k_min = 0.05;  // spring stop [m]
  double g = 9.81;        // [m/s^2]
  double k = 0.0;         // [N/m] (k, or gamma = k l0 / (M g); required)
  double theta_td = 103.0 * 3.14159265358979323846 / 180.0;  // nominal touch-down angle (Fig. 5)
  double l_c1 = 0.0, l_c2 = 0.0;                             // nominal actuator targets [m]
  double v_c = 0.5;          // actuator speed of the l_c element [m/s]
  double l_act_max = 0.1;    // |l_act| limit [m]
  double v_act_max = 1.0;    // |v_act| limit [m/s]
  double l_c_max = 0.05;     // |l_c1|, |l_c2| bound [m]
  bool pfl = true;           // feedback = pfl (true) or none
  bool approximate = false;  // stance = approximate
  bool td_tension = false;   // td_tension = allow: a spring pre-extended at touch-down may pull
  // Approximate map: take-off root bracket tolerance [s] and iteration cap.
  double approx_time_tol = 1e-12;
  int approx_max_iter = 60;
  // Approximate map: the angle solution (0 = first_order, the paper's; 1 = linear, eq. (8)
  // integrated on the exact leg solution, aslip_approx.hpp) and its RK4 steps per segment.
  int approx_angle = 0;
  int approx_angle_steps = 16;

  // The declarative spec: the defaults above are the job table's defaults.
  static const ParamSpecBinder<AslipParams>& Spec();
  static ParamTable Table() { return Spec().Table(); }
  static AslipParams FromParams(const ParamSet& p, const std::string& file) {
    return Spec().Make(p, file);
  }
};

// The stance phase as an engine System. Domain = phase * 15 + motion * 5 + mode: phase 0
// while the leg shortens, 1 after the bottom; motion of l_c: 0 arrived (or target 0),
// 1 moving up at +v_c, 2 moving down at -v_c; mode = actuator mode (enum Mode).
class AslipStance {
 public:
  static constexpr int kDim = 7;
  using State = std::array<double, kDim>;
  enum Index { kX = 0, kY, kXd, kYd, kLact, kLc, kWork };
  enum Mode { kTrack = 0, kPosHigh, kPosLow, kRateUp, kRateDown };
  enum Guard {
    kTakeOff = 0,  // F falls to 0
    kFell,         // y falls to 0
    kBackwards,    // xdot falls to 0
    kBottom,       // spring length falls to l_k_min
    kPhase,        // l' rises through 0 (phase 0 only)
    kLcArrive,     // l_c reaches its target (moving only)
    kUpper,        // +l_act_max: entered (track, rate-up) or left (pos-high)
    kLower,        // -l_act_max: entered (track, rate-down) or left (pos-low)
    kRateP,        // +v_act_max exceeded (track) or caught up (rate-up)
    kRateN,        // -v_act_max exceeded (track) or caught up (rate-down)
    kNumGuards
  };
  static constexpr int kNumDomains = 30;  // phase 0..1, motion 0..2, mode 0..4
  // Per-domain guard lists (built at compile time from the rules in GuardActive()).
  static constexpr bool GuardActive(int d, int g) {
    const int phase = d / 15, motion = (d / 5) % 3, mode = d % 5;
    switch (g) {
      case kPhase:
        return phase == 0;
      case kLcArrive:
        return motion != 0;
      case kUpper:
        return mode == kTrack || mode == kPosHigh || mode == kRateUp;
      case kLower:
        return mode == kTrack || mode == kPosLow || mode == kRateDown;
      case kRateP:
        return mode == kTrack || mode == kRateUp;
      case kRateN:
        return mode == kTrack || mode == kRateDown;
      default:
        return true;  // take-off, fell, backwards, spring stop
    }
  }
  // Crossing direction: the limits are left (falling) in the mode they hold, entered
  // (rising) otherwise; the other guards fire when their value falls through 0.
  static constexpr bool GuardFalls(int d, int g) {
    const int mode = d % 5;
    switch (g) {
      case kPhase:
      case kLcArrive:
        return false;
      case kUpper:
        return mode == kPosHigh;
      case kLower:
        return mode == kPosLow;
      case kRateP:
        return mode == kRateUp;
      case kRateN:
        return mode == kRateDown;
      default:
        return true;  // take-off, fell, backwards, spring stop
    }
  }
  struct GuardList {
    signed char n[kNumDomains];
    signed char g[kNumDomains][kNumGuards];
    bool falls[kNumDomains][kNumGuards];
  };
  static constexpr GuardList MakeGuardList() {
    GuardList l{};
    for (int d = 0; d < kNumDomains; ++d) {
      l.n[d] = 0;
      for (int g = 0; g < kNumGuards; ++g)
        if (GuardActive(d, g)) {
          l.falls[d][l.n[d]] = GuardFalls(d, g);
          l.g[d][l.n[d]++] = static_cast<signed char>(g);
        }
    }
    return l;
  }
  static const GuardList kGuardList;
  static int Phase(int d) { return d / 15; }
  static int Motion(int d) { return (d / 5) % 3; }
  static Mode ModeOf(int d) { return static_cast<Mode>(d % 5); }
  static int Domain(int phase, int motion, Mode m) { return phase * 15 + motion * 5 + m; }
  // Motion of l_c from `from` toward `target`.
  static int MotionToward(double from, double target) {
    return target > from ? 1 : (target < from ? 2 : 0);
  }

  // l_c1, l_c2: the targets of this step (inputs).
  AslipStance(const AslipParams& p, double l_c1, double l_c2);

  // Kinematics and actuator command of a state in a domain.
  struct Eval {
    double l, inv_l, ld, s, c, thd;  // leg length, 1/l, rate, sin/cos(theta), thetadot
    double l_nl, v_nl;               // eq. (4) and its rate
    double v_c;                      // l_c rate in this domain
    double l_c;                      // l_c
    double l_cmd, v_cmd;             // commanded actuator length and rate
    double l_act, v_act;             // actual (after saturation)
    double force;                    // F = k (l0 + l_act - l) [N]
  };
  Eval Evaluate(int d, const State& x) const;
  // Evaluate() memoised on (d, t, x): the engine asks every guard at the same point, and the
  // observer asks again. The stance object is built per Map() call, so this is per thread.
  const Eval& EvaluateCached(int d, double t, const State& x) const;

  void Flow(int d, double, const State& x, State& dx) const;
  // Guards are listed per domain (engine index i = 0 .. NumGuards(d) - 1, in the order of enum
  // Guard): a guard that cannot fire in a domain (kPhase after the bottom, kLcArrive while
  // l_c rests, the limits a mode cannot reach) is not in its list, so it costs nothing.
  int NumGuards(int d) const { return kGuardList.n[d]; }
  // The Guard of engine index i in domain d.
  static Guard GlobalGuard(int d, int i) { return static_cast<Guard>(kGuardList.g[d][i]); }
  hybrid::GuardDirection Direction(int d, int i) const {
    return kGuardList.falls[d][i] ? hybrid::GuardDirection::kFalling
                                  : hybrid::GuardDirection::kRising;
  }
  double GuardValue(int d, int i, double t, const State& x) const;
  // All listed guard values at once (one kinematics evaluation; hybrid/engine.hpp).
  void GuardValues(int d, double t, const State& x, double* v) const;
  hybrid::Jump OnGuard(int d, int i, double, State& x) const;

  // Domain (and l_act) for a state whose actuator is at its command: tracking, or the
  // saturation the command already violates. Used at touch-down and on leaving a saturation.
  int EnterTracking(int phase, int motion, State& x) const;
  // Leaving a position limit (l_act held at the limit): rate-saturated or tracking.
  int RateOrTrack(int phase, int motion, State& x) const;
  // Sets x[kLact] to the actual actuator length of domain d (it is algebraic when tracking).
  void SyncLact(int d, State& x) const;
  double Target(int phase) const { return phase == 0 ? l_c1_ : l_c2_; }
  const AslipParams& params() const { return p_; }

 private:
  // The values of all guards (listed in d or not) from an evaluation of (d, x).
  void AllGuards(int d, const Eval& e, const State& x, double* all) const;

  AslipParams p_;
  double l_c1_, l_c2_;
  double inv_w2_;    // M / k
  double w2_;        // k / M
  double inv_m_;     // 1 / M
  double inv_mgl0_;  // 1 / (M g l0): the work state is integrated in units of M g l0
  mutable int cache_d_ = -1;
  mutable double cache_t_ = 0.0;
  mutable State cache_x_{};
  mutable Eval cache_e_{};
};

inline AslipStance::Eval AslipStance::Evaluate(int d, const State& x) const {
  Eval e;
  const double l2 = x[kX] * x[kX] + x[kY] * x[kY];
  const double inv_l2 = 1.0 / l2;  // the division does not wait for the square root
  e.l = std::sqrt(l2);
  const double inv_l = e.l * inv_l2;
  e.inv_l = inv_l;
  e.s = x[kY] * inv_l;
  e.c = x[kX] * inv_l;
  e.ld = (x[kX] * x[kXd] + x[kY] * x[kYd]) * inv_l;
  e.thd = (x[kX] * x[kYd] - x[kY] * x[kXd]) * inv_l2;
  if (p_.pfl) {
    e.l_nl = (p_.g * e.s - e.l * e.thd * e.thd) * inv_w2_;         // eq. (4)
    e.v_nl = 3.0 * e.thd * (p_.g * e.c + e.ld * e.thd) * inv_w2_;  // d/dt of eq. (4)
  } else {
    e.l_nl = 0.0;
    e.v_nl = 0.0;
  }
  const int m = Motion(d);
  e.v_c = m == 1 ? p_.v_c : (m == 2 ? -p_.v_c : 0.0);
  e.l_c = x[kLc];
  e.l_cmd = e.l_nl + e.l_c;
  e.v_cmd = e.v_nl + e.v_c;
  switch (ModeOf(d)) {
    case kTrack:
      e.l_act = e.l_cmd;
      e.v_act = e.v_cmd;
      break;
    case kPosHigh:
      e.l_act = p_.l_act_max;
      e.v_act = 0.0;
      break;
    case kPosLow:
      e.l_act = -p_.l_act_max;
      e.v_act = 0.0;
      break;
    case kRateUp:
      e.l_act = x[kLact];
      e.v_act = p_.v_act_max;
      break;
    default:
      e.l_act = x[kLact];
      e.v_act = -p_.v_act_max;
      break;
  }
  e.force = p_.k * (p_.l0 + e.l_act - e.l);
  return e;
}

// The flow evaluates only what the derivative needs, arranged so that the square root and the
// division run side by side (1/l = l / l^2) and the acceleration does not wait for l_act:
// with F = k (l0 + l_act - l), w^2 = k / M and, when tracking with the cancellation,
// l_act = l_nl + l_c and w^2 l_nl / l = g y / l^2 - thetadot^2 (eq. (4)),
//   F / (M l) = w^2 (l0 + l_c) / l + g y / l^2 - thetadot^2 - w^2.
inline void AslipStance::Flow(int d, double, const State& x, State& dx) const {
  const double px = x[kX], py = x[kY], vx = x[kXd], vy = x[kYd];
  const double l2 = px * px + py * py;
  const double inv_l2 = 1.0 / l2;
  const double l = std::sqrt(l2);
  const double inv_l = l * inv_l2;
  const int motion = Motion(d);
  const double v_c = motion == 1 ? p_.v_c : (motion == 2 ? -p_.v_c : 0.0);
  double l_act, v_act, a;
  const Mode m = ModeOf(d);
  if (m == kTrack && p_.pfl) {
    const double thd = (px * vy - py * vx) * inv_l2;
    const double thd2 = thd * thd;
    a = w2_ * (p_.l0 + x[kLc]) * inv_l + (p_.g * py * inv_l2 - thd2) - w2_;
    const double l_nl = (p_.g * py * inv_l - l * thd2) * inv_w2_;  // eq. (4)
    const double ld = (px * vx + py * vy) * inv_l;
    const double v_nl = 3.0 * thd * (p_.g * px * inv_l + ld * thd) * inv_w2_;
    l_act = l_nl + x[kLc];
    v_act = v_nl + v_c;
  } else {
    switch (m) {
      case kTrack:
        l_act = x[kLc];
        v_act = v_c;
        break;
      case kPosHigh:
        l_act = p_.l_act_max;
        v_act = 0.0;
        break;
      case kPosLow:
        l_act = -p_.l_act_max;
        v_act = 0.0;
        break;
      case kRateUp:
        l_act = x[kLact];
        v_act = p_.v_act_max;
        break;
      default:
        l_act = x[kLact];
        v_act = -p_.v_act_max;
        break;
    }
    a = w2_ * (p_.l0 + l_act) * inv_l - w2_;
  }
  dx[kX] = vx;
  dx[kY] = vy;
  dx[kXd] = a * px;
  dx[kYd] = a * py - p_.g;
  dx[kLact] = v_act;
  dx[kLc] = v_c;
  // Actuator power dE/dt = F v_act, in M g l0.
  dx[kWork] = p_.k * (p_.l0 + l_act - l) * v_act * inv_mgl0_;
}

class AslipModel : public Model, public ApproximateStanceMap, public FootPlacement {
 public:
  enum StateIndex { kY = 0, kXdot = 1 };
  enum InputIndex { kThetaTd = 0, kLc1 = 1, kLc2 = 2 };
  // Extras (the step and phase times and the step length are MapResult's standard outputs).
  enum Extra {
    kTdYdot = 0,  // vertical velocity at touch-down [m/s]
    kLnlTd,       // l_nl at touch-down (spring pre-compression) [m]
    kBottomTime,  // touch-down -> bottom (l' = 0) [s]
    kBottomL,     // leg length at the bottom [m]
    kToX,         // mass x from the foot at take-off [m]
    kToY,
    kToXdot,
    kToYdot,
    kThetaTo,       // take-off leg angle [rad]
    kLactTo,        // actuator length at take-off [m]
    kDeltaEnergy,   // E_a,next - E_a, eq. (11) [J]
    kActuatorWork,  // work done by the actuator, pre-compression included [J]
    kMaxLact,       // max |l_act| over stance [m]
    kMaxVact,       // max |v_act| [m/s]
    kMaxLnl,        // max |l_nl| [m]
    kMaxVnl,        // max |v_nl| [m/s]
    kMinLk,         // min spring length [m]
    kSaturated,     // 1 if any actuator limit was hit, else 0
    kSatEvents,     // number of saturation entries
    kNumExtras
  };

  AslipModel(const AslipParams& p, const hybrid::IntegratorOptions& opt);

  static const ModelInfo& Describe();
  const ModelInfo& Info() const override { return Describe(); }
  int HeightIndex() const override { return kY; }
  Vec NominalInput() const override;
  // The apex controller's default box: theta_td in [85, 170] deg (Fig. 10), |l_c| <= l_c_max.
  void DefaultInputBounds(Vec* lower, Vec* upper) const override;
  MapResult Map(const Vec& s, const Vec& u, Trajectory* traj = nullptr) const override;
  std::vector<Vec> NeutralLeftVectors(const Vec& s, const Vec& u) const override;

  // Both stance maps, whatever the `stance` parameter says (for comparisons and tests).
  const ApproximateStanceMap* AsApproximateStanceMap() const override { return this; }
  MapResult MapNumerical(const Vec& s, const Vec& u, Trajectory* traj = nullptr) const override;
  // Extras kMaxLact .. kMinLk, the saturation flag and the forward-velocity and spring-stop
  // checks are evaluated at touch-down, the segment boundaries and take-off only (the closed
  // forms are not sampled in between); actuator_work is NaN (not part of the approximation).
  MapResult MapApproximate(const Vec& s, const Vec& u) const override;

  // The foot lands l0 cos(theta_td) behind the mass at touch-down (sec. V).
  const FootPlacement* AsFootPlacement() const override { return this; }
  double FootX(double x_apex, const Vec& s, const Vec& u, double td_time) const override {
    return x_apex + s[kXdot] * td_time - p_.l0 * std::cos(u[kThetaTd]);
  }

  const AslipParams& params() const { return p_; }
  double ApexEnergy(double y, double xdot) const {
    return p_.mass * (p_.g * y + 0.5 * xdot * xdot);
  }

 private:
  struct TouchDown;
  bool Prepare(const Vec& s, const Vec& u, MapResult& r, TouchDown& td) const;
  void Finish(const TouchDown& td, double t_stance, const std::array<double, 4>& to, double work,
              MapResult& r) const;

  AslipParams p_;
  hybrid::IntegratorOptions opt_;
};

}  // namespace hopstab::models
