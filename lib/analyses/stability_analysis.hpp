// `stability`: fixed point of the return map (Newton, neutral directions pinned), its
// Jacobian (exact or central differences), all eigenvalues, the effective ones, lambda_max
// and a stable flag; optionally warm starts and stability boundaries along the grid's fastest
// axis (stability_line.hpp). Usable with any model; the model declares its neutral directions.
#pragma once

#include "analyses/analysis.hpp"
#include "analyses/stability_line.hpp"
#include "poincare/options.hpp"

namespace hopstab::analyses {

class StabilityAnalysis : public Analysis {
 public:
  StabilityAnalysis(const models::Model& probe, const poincare::NewtonOptions& opt,
                    const LineOptions& line);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  poincare::NewtonOptions opt_;
  LineOptions line_;
  size_t n_ = 0, n_eff_ = 0;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
