// `map`: one return-map step per grid point. Fields: the next section state, the model's
// standard outputs it reports (step and phase times, step length) and its extras.
#pragma once

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

class MapAnalysis : public Analysis {
 public:
  explicit MapAnalysis(const models::Model& probe);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
