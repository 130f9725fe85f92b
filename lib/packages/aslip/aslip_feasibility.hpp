// `aslip_feasibility`: can the two-element strategy perform a symmetric jump from this apex
// within a given allocation of the actuator budget to the nonlinear part? (Piovan & Byl,
// sec. IV-A, Fig. 7.)
//
// Reading of the garbled allocation: the text's "l_nl <= 0.5 l0 and v_nl <= 0.5 l0/tau" is a
// share of the budget |l_act| <= 0.1 l0, |v_act| <= l0/tau, i.e. max |l_nl| <= 0.05 l0 and
// max |v_nl| <= 0.5 l0/tau for Fig. 7(a) and 0.04 l0, 0.3 l0/tau for Fig. 7(b) (the values
// Fig. 8's caption also uses). They are the parameters l_nl_max, v_nl_max.
// Symmetric jump: l_c1 = l_c2 = 0 and the touch-down angle for which the stance is symmetric
// about the vertical, theta_to = pi - theta_td, found by a scan over
// [theta_lo, theta_hi] and bisection. Run it with actuator limits that do not bind
// (model.l_act_max, model.v_act_max large), so the extras measure what the cancellation
// needs. Feasible: the jump succeeds (forward motion, apex above l0, spring above
// l_k_min) and both maxima are within the allocation.
#pragma once

#include "analyses/analysis.hpp"
#include "common/param_binder.hpp"

namespace hopstab::analyses {

struct AslipFeasibilityOptions {
  double l_nl_max = 0.05;                                 // [m]
  double v_nl_max = 0.5;                                  // [m/s]
  double theta_lo = 90.5 * 3.14159265358979323846 / 180;  // [rad]
  double theta_hi = 170 * 3.14159265358979323846 / 180;   // [rad]
  int scan = 80;                                          // scan intervals
  double theta_tol = 1e-10;  // bisection stops below this bracket [rad]
  int max_iter = 80;
  // The [analysis] keys, each bound to its member (the default is the member's initializer).
  static const ParamSpecBinder<AslipFeasibilityOptions>& Spec();
  static const ParamTable& Table();
  static AslipFeasibilityOptions FromParams(const ParamSet& p);
};

class AslipFeasibilityAnalysis : public Analysis {
 public:
  explicit AslipFeasibilityAnalysis(const AslipFeasibilityOptions& o);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  AslipFeasibilityOptions o_;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
