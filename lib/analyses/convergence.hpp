// `convergence`: the history of an apex controller in the loop (Piovan & Byl, Figs. 11-12),
// generic over the model and the controller. Per point: from the initial apex s0 (the state
// keys), n_steps apex-to-apex steps of the job's model (the plant) with the controller of the
// `controller` key choosing the input at each apex; stored per step as fixed-length arrays with
// a valid count: apex states, errors to the target s_des,0 (eqs. (15)-(16)), the percentage
// distance J of eq. (14) of each apex to s_des,0, inputs, the desired apex the controller used
// (it moves under the adaptive law), the optimiser's predicted J and its evaluations.
//
// Also here, shared with `recovery`: the [analysis] keys that choose a controller, and the
// closed-loop runner that records the controller's decisions.
//   controller = none | apex | adaptive   (none: the model's nominal input at every apex)
//   target     = initial | given   s_des,0 = s0 (steady-state hopping at the initial apex, as
//                read from Fig. 12 "initial and desired apex state") or the target_<c> keys
//   sigma_<c>  adaptive gains of eqs. (15)-(16) (paper: 0.8); 0 = one-step control
//   inner_map, u<i>_min/max, scale_<c>, opt_*: control::ApexControlOptions::Table()
// The controller's inner model is the plant with the map chosen by inner_map (for the active
// SLIP, auto = the closed-form approximate stance whatever the plant's `stance` says), so
// `[model] stance = numerical` + `inner_map = auto` is the paper's "approximate map inside the
// optimiser, numerical map as the plant".
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "analyses/analysis.hpp"
#include "control/controller.hpp"

namespace hopstab::analyses {

ParamTable LoopControllerKeys(const models::ModelEntry& e);
// nullptr for controller = none; `target` = s_des,0 (empty: the apex each run starts from).
// Throws ConfigError for combinations the model cannot do.
std::unique_ptr<control::Controller> MakeLoopController(const ParamSet& p,
                                                        const models::Model& probe,
                                                        const std::string& file,
                                                        const models::Vec& target = {});
// s_des,0 for a run from s0 (target = initial: s0).
models::Vec LoopTarget(const models::Model& m, const ParamSet& p, const models::Vec& s0);
// The eq. (14) scales (scale_<c> keys).
models::Vec LoopScales(const models::Model& m, const ParamSet& p);

struct ControlledRun {
  Status status;                     // kOk, or the first failure (controller or plant)
  std::vector<models::Vec> apex;     // apex 0 .. apex k as the plant saw them
  std::vector<models::Vec> inputs;   // input used from apex k
  std::vector<models::Vec> desired;  // desired apex of decision k (apex controllers; else NaN)
  std::vector<double> predicted;     // optimiser's J at decision k (NaN without one)
  std::vector<double> evals;         // optimiser evaluations at decision k
};
// n_steps plant steps from s0 with `ctrl` (null: nominal input) choosing at each apex, the
// controller's target being `target`. `first_offset`, when not null, is added to the state the
// plant steps from at apex 0 only, after the controller has decided from s0 (an unforeseen
// change, e.g. the terrain: see recovery.hpp); apex[0] then holds s0 + first_offset.
// `replan`, when set, may change the apex-0 input once the plant's true state s0 + first_offset
// is known (the stance re-plan of sec. VI-A).
// `per_step`, when not null, disturbs every step k instead: the controller decides from
// s_k + believed[k], the plant steps from s_k + actual[k] (e.g. rough terrain with faulty height
// estimates), and `replan` is called at every step with the true state.
struct StepDisturbance {
  std::vector<models::Vec> actual, believed;  // one per step
};
ControlledRun RunControlled(
    const models::Model& plant, const control::Controller* ctrl, const models::Vec& s0, int n_steps,
    const models::Vec* first_offset = nullptr,
    const std::function<void(const models::Vec& s_true, models::Vec& u)>& replan = {},
    const StepDisturbance* per_step = nullptr);

class ConvergenceAnalysis : public Analysis {
 public:
  ConvergenceAnalysis(const models::Model& probe, const ParamSet& base, const std::string& file);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }
  Status Run(const PointContext& ctx, double* out) const override;

  static AnalysisEntry Entry();

 private:
  int n_ = 0;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
