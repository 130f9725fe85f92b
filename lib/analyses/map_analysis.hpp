// `map`: one return-map step per grid point. Fields: the next section state, the model's
// extras (touch-down and take-off states and times, ...).
#pragma once

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

class MapAnalysis : public Analysis {
 public:
  explicit MapAnalysis(const models::Model& probe);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }
  Status Run(const PointContext& ctx, double* out) const override;

  static AnalysisEntry Entry();

 private:
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
