// `foothold`: foothold placement over a planning horizon (Piovan & Byl, sec. V-C, Figs. 13, 14,
// 18) with control::FootholdPlanner in the loop on the job's model (the plant; the active SLIP).
// Footholds: first_foothold, then seeded random spacings uniform in [spacing_min, spacing_max]
// (seed = the job's seed and the point index; Fig. 14: (0.3 l0, l0), Fig. 18: [0.6, 1.2] m).
// Per step the actual touch-down point on the plant and its distance to the nearest foothold;
// the mean of those distances; the planner's evaluations per decision (its computation cost;
// the wall time is not stored, results must be bit-identical across runs).
#pragma once

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

class FootholdAnalysis : public Analysis {
 public:
  FootholdAnalysis(const models::Model& probe, const ParamSet& base, const std::string& file);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }
  Status Run(const PointContext& ctx, double* out) const override;

  static AnalysisEntry Entry();

 private:
  int n_ = 0, n_foot_ = 0;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
