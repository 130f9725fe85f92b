// The closed-loop runner shared by every analysis that puts a controller in the loop
// (`response`, `robustness`, `convergence`, `recovery`; Sharbafi et al. sec. III, Piovan & Byl
// secs. V-VI): apex-to-apex steps of a model (the plant) with a controller choosing the input at
// each apex, optional disturbances between what the controller sees and what the plant does,
// an optional re-plan hook, and what the caller asks to be recorded.
//
// Step k (k = 0 .. n_steps - 1) from the apex s_k:
//   1. decision: u_k = nominal input, or Controller::Decide(s_k + believed[k]) (believed = 0
//      without per-step disturbances); a failed decision ends the run with its status and
//      records nothing for step k (there is no input);
//   2. disturbance: the plant's state becomes s_k + actual[k] (per_step), or s_0 + first_offset
//      at k = 0 (first_offset); after a disturbance, `replan` (if set) may change u_k knowing
//      the plant's true state (the stance re-plan of Piovan & Byl sec. VI-A);
//   3. the plant's map from that state with u_k gives s_{k+1}.
// apex[0] is the plant's first state (s0 + first_offset when given, else s0), apex[k] (k >= 1)
// the map's results, all as the plant saw them.
//
// Failed steps (the rule, one for every analysis): when the plant's map fails at step k, the
// input of step k IS recorded (inputs[k], with its decision info, and the samples the map
// produced before it failed when trajectories are recorded), apex[k + 1] and t[k + 1] are not;
// the run ends with the map's status. So after a map failure inputs.size() == apex.size() (the
// last input is the one that led to the failure), otherwise inputs.size() == apex.size() - 1.
//
// Recording (ClosedLoopOptions): apex times (from the model's `step_time` extra; NaN if it has
// none), continuous trajectories with times from apex 0, and decision info (DecisionInfo cost
// and iterations, the desired apex the controller aimed at, via `desired`).
#pragma once

#include <functional>
#include <vector>

#include "common/status.hpp"
#include "control/controller.hpp"
#include "models/model.hpp"

namespace hopstab::control {

// Per-step disturbances: the controller decides from s_k + believed[k], the plant steps from
// s_k + actual[k] (e.g. rough terrain with faulty height estimates). One entry per step.
struct StepDisturbance {
  std::vector<Vec> actual, believed;
};

struct ClosedLoopOptions {
  int n_steps = 0;                            // step cap: maps attempted at most
  const Vec* first_offset = nullptr;          // unforeseen offset of the plant's apex 0 (or null)
  const StepDisturbance* per_step = nullptr;  // per-step disturbances (or null)
  // Called after each disturbance with the plant's true state; may change the input.
  std::function<void(const Vec& s_true, Vec& u)> replan;
  bool record_times = false;       // ClosedLoopRun::t
  bool record_trajectory = false;  // ClosedLoopRun::traj
  bool record_decisions = false;   // ClosedLoopRun::desired / cost / iterations
  // The desired apex of the last decision, read from the controller's state (apex
  // controllers); empty = none (desired is then NaN).
  std::function<Vec(const ControllerState&)> desired;
};

struct ClosedLoopRun {
  Status status;                   // kOk, or the first failure (controller or plant)
  std::vector<Vec> apex;           // apex 0 .. apex k as the plant saw them
  std::vector<Vec> inputs;         // input used from apex k (see the failed-step rule)
  std::vector<double> t;           // time of each apex [s], t[0] = 0 (record_times)
  models::Trajectory traj;         // samples, times from apex 0 (record_trajectory)
  std::vector<Vec> desired;        // desired apex of decision k, NaN without (record_decisions)
  std::vector<double> cost;        // DecisionInfo::cost of decision k, NaN without one
  std::vector<double> iterations;  // DecisionInfo::iterations of decision k
};

// `ctrl` may be null (the model's nominal input at every apex).
ClosedLoopRun RunClosedLoop(const models::Model& plant, const Controller* ctrl, const Vec& s0,
                            const ClosedLoopOptions& o);

}  // namespace hopstab::control
