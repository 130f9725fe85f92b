// The engine System of the series-elastic leg (hybrid/engine.hpp): four contact domains, the
// contact guards of contact.hpp, and the digital controller as sample-time events.
//
// Domains: flight, stick (foot fixed), slip + (foot sliding to +x, friction -mu N), slip -.
// Guards (each with its declared crossing direction):
//   flight:  touch-down (y_fp - ground falling)   -> eq. (11) impact, then stick / slip / flight
//            apex (y' falling, when stop_at_apex, after a lift-off) -> section reached
//   stick:   lift-off (lambda_N falling)           -> flight
//            cone (lambda_T - mu lambda_N rising)  -> slip -;  (-lambda_T - mu lambda_N) -> slip +
//   slip:    lift-off (lambda_N falling)           -> flight
//            slip stop (x_fp' through 0)           -> stick if the stick forces are in the cone,
//                                                     else slip the way they point
//   all:     sample (t - t_next rising)            -> the controller runs (RunContext::Sample)
//            fell (body height y falling through the ground + l_min), knee straight (gamma_K
//            falling through knee_min)             -> stop with kFell / kActuatorLimit
//            stop time (t - t_stop rising)         -> section reached (tests, fixed horizons)
//
// Digital control (sec. II, "discrete sampling, delays"): the controller is sampled every
// sample_time as an engine event, never by fixed-step integration: between samples the motor
// set-points are held (zero-order hold) and the flow is smooth, so the stepper integrates it at
// full accuracy and restarts at each sample. A command computed at sample k reaches the servo
// at sample k + DelaySamples() (the delay rounded to the sample grid).
//
// The System itself is immutable; what changes during one simulation (the command held, the
// delay line, the controller's phase and records) lives in the RunContext the caller owns, so a
// model can still serve many threads (each simulation has its own context).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "hybrid/engine.hpp"
#include "packages/sea_leg/contact.hpp"
#include "packages/sea_leg/dynamics.hpp"

namespace hopstab::sea_leg {

enum Domain { kFlight = 0, kStick, kSlipPos, kSlipNeg, kNumDomains };

// What the controller may read at a sample: motor encoders and spring deflections (the
// transitions use only these, sec. II), plus the body's vertical state for the flight-time
// estimate of eq. (10) ("a simplified model provided with the system states at lift-off").
struct Sensors {
  double t = 0.0;
  std::array<double, 2> phi{}, omega{}, delta{};  // [hip, knee]
  double y = 0.0, yd = 0.0;
};

class SampledController {
 public:
  virtual ~SampledController() = default;
  virtual MotorCommand Sample(const Sensors& s) = 0;
};

// Contact events of one simulation, for the per-jump outputs.
struct ContactLog {
  int touchdowns = 0, liftoffs = 0, slip_phases = 0;
  double t_touchdown = std::numeric_limits<double>::quiet_NaN();   // first touch-down [s]
  double t_liftoff = std::numeric_limits<double>::quiet_NaN();     // last lift-off [s]
  double x_touchdown = std::numeric_limits<double>::quiet_NaN();   // foot x at first touch-down
  double x_liftoff = std::numeric_limits<double>::quiet_NaN();     // foot x at last lift-off
  double yd_touchdown = std::numeric_limits<double>::quiet_NaN();  // body y' before impact
  ImpactSolution impact;                                           // first touch-down's impact
  double impact_energy_loss = 0.0;                                 // [J], all impacts
  double peak_slip_speed = 0.0;  // max |x_fp'| on the ground seen at steps and events [m/s]
  bool singular = false;         // a slip domain without a positive normal-force denominator
  int painleve_liftoffs = 0;     // such slips resolved as separation (free foot rising)
};

struct RunContext {
  SampledController* controller = nullptr;  // null: the held command never changes
  bool sampling = true;                     // false: no sample events (passive tests)
  double t0 = 0.0;                          // time of sample 0
  int k = 0;                                // index of the next sample
  MotorCommand applied;                     // set-points the servos hold now
  std::vector<MotorCommand> delay_line;     // ring of DelaySamples() + 1 commands
  bool stop_at_apex = false;
  double t_stop = std::numeric_limits<double>::infinity();
  ContactLog log;
  // The terms and contact forces of the last flow or guard evaluation. Dormand-Prince's last
  // stage of a step is the flow at the step end, where the engine then evaluates the guards and
  // the observer sees the step: both reuse it instead of evaluating the leg and solving the
  // contact again (5 % of a jump's instructions, callgrind). Terms and forces depend on the state
  // and domain only, never on the held command; valid only for the same domain, time and
  // state, so results are bit for bit those without it.
  struct EvalCache {
    int domain = -1;
    double t = std::numeric_limits<double>::quiet_NaN();
    State x{};
    Terms terms;
    Vec2 lambda = Vec2::Zero();  // [lambda_N, lambda_T] (zero in flight)
    bool Holds(int d, double tt, const State& xx) const {
      return d == domain && tt == t && xx == x;
    }
  } last;

  // Fill the delay line with `cmd` (what the servos held before t0) and run sample 0 at t0.
  void Start(const SeaLeg& leg, double t0_, const MotorCommand& cmd, const State& x);
  // Run the sample due at t (reads the sensors, pushes the command through the delay line).
  void Sample(double t, const State& x);
  double NextSampleTime(const SeaLeg& leg) const { return t0 + k * leg.params().sample_time; }
};

class SeaLegSystem {
 public:
  static constexpr int kDim = sea_leg::kDim;
  using State = sea_leg::State;
  enum GuardKind {
    kTouchDown = 0,
    kApex,
    kLiftOff,
    kConeNeg,   // lambda_T - mu lambda_N rising: friction at +mu N, foot starts sliding -x
    kConePos,   // -lambda_T - mu lambda_N rising
    kSlipStop,  // x_fp' through zero
    kFell,
    kKneeLimit,
    kSample,
    kStopTime,
    kNumKinds
  };

  SeaLegSystem(const SeaLeg& leg, RunContext* ctx) : leg_(leg), ctx_(ctx) {}

  void Flow(int domain, double t, const State& x, State& dxdt) const;
  int NumGuards(int domain) const;
  hybrid::GuardDirection Direction(int domain, int guard) const;
  double GuardValue(int domain, int guard, double t, const State& x) const;
  void GuardValues(int domain, double t, const State& x, double* v) const;
  hybrid::Jump OnGuard(int domain, int guard, double t, State& x) const;

  GuardKind Kind(int domain, int guard) const;
  // Contact forces [lambda_N, lambda_T] of a domain at x (zero in flight).
  Vec2 ContactForce(int domain, const State& x) const;
  // The consistent mode of a foot resting on the ground (normal velocity zero) at x:
  // slip if it slides faster than slip_speed_tol, else stick if the stick forces are in the
  // cone, else slip the way they point; flight if the normal force would pull.
  int ChooseGroundDomain(const State& x) const;
  double ApexValue(const State& x) const;

 private:
  const SeaLeg& leg_;
  RunContext* ctx_;
};

}  // namespace hopstab::sea_leg
