// `stability`: fixed point of the return map (Newton, neutral directions pinned), its
// Jacobian (exact or central differences), all eigenvalues, the effective ones, lambda_max
// and a stable flag; optionally warm starts along the grid's fastest axis and stability
// boundaries along it and the second-fastest (stability_line.hpp). Usable with any model; the model
// declares its neutral directions.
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
  // Cross-axis boundaries look ahead to the next line: chunks of 8 lines solve about 1/8
  // of the points twice instead of every point.
  std::uint64_t PreferredChunkLines() const override { return line_.cross ? 8 : 0; }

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
