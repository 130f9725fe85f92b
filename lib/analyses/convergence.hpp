// `convergence`: the history of an apex controller in the loop (Piovan & Byl, Figs. 11-12),
// generic over the model and the controller. Per point: from the initial apex s0 (the state
// keys), n_steps apex-to-apex steps of the job's model (the plant) with the controller of the
// `controller` key choosing the input at each apex; stored per step as fixed-length arrays with
// a valid count: apex states, errors to the target s_des,0 (eqs. (15)-(16)), the percentage
// distance J of eq. (14) of each apex to s_des,0, inputs, the desired apex the controller used
// (it moves under the adaptive law; NaN for controllers without one), the optimiser's
// predicted J and its evaluations (NaN / 0 for gain laws such as the TSLIP VPP controllers).
//
// Keys: the controller keys of control/controller_registry.hpp (controller = none, or any
// controller registered for the model: aslip apex | adaptive, tslip also vpp_deadbeat |
// vpp_lqr, ...), and
//   target     = initial | given   s_des,0 = s0 (steady-state hopping at the initial apex, as
//                read from Fig. 12 "initial and desired apex state") or the target_<c> keys
//   scale_<c>  the eq. (14) scales (paper l0 = 1 m, l0/tau = 1 m/s)
// For the apex controllers: sigma_<c> adaptive gains of eqs. (15)-(16) (paper: 0.8; 0 =
// one-step control), inner_map, u<i>_min/max, opt_* (control::ApexControlOptions::Table()).
// Their inner model is the plant with the map chosen by inner_map (for the active SLIP, auto =
// the closed-form approximate stance whatever the plant's `stance` says), so
// `[model] stance = numerical` + `inner_map = auto` is the paper's "approximate map inside the
// optimiser, numerical map as the plant". The run is control::RunClosedLoop (its failed-step
// rule: the input of a failed step is stored, the apex it did not reach is not).
#pragma once

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

class ConvergenceAnalysis : public Analysis {
 public:
  ConvergenceAnalysis(const models::Model& probe, const ParamSet& base, const std::string& file);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }
  bool KeepsPartialResults() const override { return true; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  int n_ = 0;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
