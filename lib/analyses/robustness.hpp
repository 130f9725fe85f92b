// `robustness`: the largest tolerable perturbation of one section-state component (Sharbafi
// et al., sec. II-B): starting from the base apex state (the state keys), component `perturb`
// is offset by direction * delta; the perturbation is tolerated when, within n_steps apices
// (open loop or with the apex controller of `controller`: any controller registered for the
// model in control/controller_registry.hpp; run by control::RunClosedLoop), the error
// |s_k[c] - base[c]| has fallen below the limit at each of the last `hold_steps` apices up to
// step n_steps:
//   criterion = absolute: limit = threshold (paper: xdot0 reduced below 0.05 m/s in 50 steps);
//   criterion = relative: limit = fraction * delta (paper: |phi0 - 90 deg| below a tenth).
// A failed step (fall, no apex, ...) is not tolerated. The limit is bracketed by doubling from
// delta_start (up to delta_cap) and refined by bisection to `resolution`; this assumes the
// tolerated set is an interval [0, delta_max]. Generic over the model.
#pragma once

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

class RobustnessAnalysis : public Analysis {
 public:
  RobustnessAnalysis(const models::Model& probe, const ParamSet& base, const std::string& file);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
