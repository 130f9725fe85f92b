// `response`: the closed- or open-loop response to a perturbed initial apex (Sharbafi et al.,
// Figs. 4, 5, 7): apex-by-apex section states and inputs, and time histories of the section
// state components sampled on a uniform time grid, as fixed-length arrays with valid counts.
// Generic over the model; an optional apex controller (analysis key `controller`: any controller
// of control/controller_registry.hpp registered for the model, e.g. the TSLIP's vpp_deadbeat /
// vpp_lqr) chooses the input at each apex, otherwise the model's nominal input is used. The run
// is control::RunClosedLoop (its failed-step rule: the input of the failed step and the samples
// it produced are stored, the apex it did not reach is not).
#pragma once

#include <vector>

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

class ResponseAnalysis : public Analysis {
 public:
  ResponseAnalysis(const models::Model& probe, const ParamSet& base, const std::string& file);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }
  bool KeepsPartialResults() const override { return true; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  int n_apex_ = 0;
  size_t n_t_ = 0;  // samples per time history
  double dt_ = 0.0;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
