// One controlled jump, apex to apex: the digital controller in the loop (system.hpp), the
// jump's standard outputs and the slip measures of Fig. 5.
#pragma once

#include <functional>
#include <limits>

#include "common/status.hpp"
#include "hybrid/options.hpp"
#include "packages/sea_leg/controller.hpp"
#include "packages/sea_leg/system.hpp"

namespace hopstab::sea_leg {

constexpr double kLoadedFraction = 1.0;

struct HopResult {
  Status status;
  State apex{};  // state at the next apex (y' = 0 in flight)
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double step_time = kNaN;       // apex -> apex [s]
  double td_time = kNaN;         // apex -> first touch-down [s]
  double stance_time = kNaN;     // first touch-down -> last lift-off [s]
  double slip_distance = kNaN;   // foot x at the last lift-off minus at the first touch-down [m]
  double peak_slip_speed = 0.0;  // max |x_fp'| on the ground (steps, events) [m/s]
  // max |lambda_T| / lambda_N while sticking and loaded (lambda_N above kLoadedFraction times
  // the leg's weight: near lift-off lambda_N -> 0 and the ratio says nothing) (steps)
  double peak_friction_ratio = 0.0;
  int painleve_liftoffs = 0;  // slips resolved as separation (system.cpp)
  double impact_lambda_n = kNaN, impact_lambda_t = kNaN;  // first touch-down impulse [N s]
  double impact_lambda_t_stick = kNaN;  // eq. (11)'s tangential impulse (sticking) [N s]
  bool sliding_impact = false;
  int touchdowns = 0, liftoffs = 0, slip_phases = 0;
  int events = 0, steps = 0;
  long rhs_evals = 0;
  double impact_loss = 0.0;  // [J]
};

// Optional per-step/event callback (domain, t, x) for trajectories.
using HopSampler = std::function<void(int domain, double t, const State& x)>;

// Simulate from `apex` (flight, y' = 0) to the next apex. `ctrl` may be null (motors hold
// `hold`); with a controller, BeginJump() is called and the servos start on its flight
// command. The sample clock starts at the apex.
HopResult SimulateHop(const SeaLeg& leg, const State& apex, HoppingController* ctrl,
                      const hybrid::IntegratorOptions& opt, const HopSampler& sampler = {});

}  // namespace hopstab::sea_leg
