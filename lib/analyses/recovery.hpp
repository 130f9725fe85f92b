// `recovery`: steps a controller needs to bring the hopper back to its apex after a
// perturbation (Piovan & Byl, Figs. 15-16), generic over the model and the controller (the
// keys of control/controller_registry.hpp: controller = none, or any controller registered
// for the model, e.g. aslip apex | adaptive, tslip vpp_deadbeat | vpp_lqr | apex | adaptive).
//
// The target is the unperturbed initial apex s0 (the state keys; target = given for another).
// Perturbations (`perturbation`):
//   terrain  the ground height changes by `terrain_step` (> 0 rises, < 0 drops) [m] under the
//            first step, unforeseen: the controller decides at apex 0 from s0 for flat ground,
//            then the plant steps from the same apex measured from the new ground, i.e. with
//            the height component `y` offset by -terrain_step (the models have no terrain
//            parameter: a terrain step is an offset of the apex height relative to the new
//            ground). Every later apex is measured from the new ground, as is the target.
//            apex_y[0] is reported relative to the new ground.
//   state    the apex-0 state is s0 + offset_<c> (the controller sees it): e.g. a push of the
//            TSLIP's trunk (offset_phi, offset_phidot) or of its speed (offset_xdot).
//   rough    rough terrain with faulty height estimates (Fig. 17): before every step k the ground
//            changes by dh_k uniform in [-rough_max, rough_max]; the controller decides from
//            y_k - (dh_k + err_k), err_k uniform in +-estimate_error, the plant steps from
//            y_k - dh_k (seeded by the job's seed and the point index); with replan = on l_c2 is
//            re-chosen at every step from the true state. The target stays s0 relative to the
//            ground; apex k is relative to the ground of the stance before it.
// replan = on (terrain only): once the true state is known, input `replan_input` of the first
// step (aslip: l_c2) is re-chosen by the controller's optimiser with the inner model from the
// true apex, the others kept (sec. VI-A; exact for the active SLIP since l_c2 acts only after
// the bottom of the stance, so choosing it at touch-down or during the first half is the same).
// Error of an apex: the percentage errors PE_c = 100 |s_c - s0_c| / scale_c of eq. (13)
// (scale_<c> keys, paper l0 = 1 m, l0/tau = 1 m/s), combined by error_norm = max (every
// component within the tolerance, Fig. 16(b)) or euclid (the J of eq. (14)) over the
// components with check_<c> = 1 (default all; check_y = 0 for the TSLIP, whose apex height is
// neutral and not controllable by the VPP angle, Sharbafi et al. eqs. 7-8: it settles at a new
// height after a perturbation that changes the energy). pe_<c> is stored for every component.
// Recovered at step k >= 1 when the error is <= tolerance at apex k and at every later apex up
// to the cap n_steps (all n_steps steps are simulated). A failed step makes the point fail (its
// status), with the history up to the failure stored (control::RunClosedLoop's rule: the input
// of the failed step is stored, the apex it did not reach is not).
#pragma once

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

class RecoveryAnalysis : public Analysis {
 public:
  RecoveryAnalysis(const models::Model& probe, const ParamSet& base, const std::string& file);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }
  bool KeepsPartialResults() const override { return true; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  int n_ = 0;
  int y_index_ = -1;  // section component named "y" (terrain perturbation)
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
