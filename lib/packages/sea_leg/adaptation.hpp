// `sea_leg_adaptation`: successive jumps of the series-elastic leg with the adaptive open-loop
// controller (sec. II-III): per-jump histories of the slip, peak slip speed, apex height,
// impact ratio and the estimate's change (eq. 4), fixed-length traces of the foot point and
// hip motor from touch-down (Fig. 5, 7) and of the knee angle and rate from apex (Fig. 8),
// and the summary numbers of the paper's claims: jumps until the slip stays below
// converge_tol (Fig. 6a), the largest slip speed while adapting (Fig. 6b), jumps until the
// apex height settles, and jumps to recover from an apex-height disturbance ("within 2
// jumps"). Uneven ground: the true ground height changes every recorded jump by a seeded
// uniform draw in [-terrain, terrain] (the controller keeps assuming 0), for the 2- vs 3-phase
// comparison.
//
// Each point starts from the standard apex (model.hpp) with zero estimates, adapts for
// pre_adapt unrecorded jumps, then records n_jumps (adapting when adapt = 1).
#pragma once

#include "analyses/analysis.hpp"
#include "models/spec.hpp"

namespace hopstab::sea_leg {

struct AdaptationOptions {
  int n_jumps = 20;
  int n_trace = 150;           // trace samples per jump, one per controller sample time
  bool adapt = true;           // eq. (4) after every recorded jump
  int pre_adapt = 0;           // unrecorded adaptation jumps first
  double converge_tol = 1e-4;  // |slip| below this counts as no slip [m]
  double settle_tol = 1e-3;    // apex height within this of its final value: settled [m]
  double estimate_tol = 0.01;  // estimate change below this: adaptation converged [rad]
  double terrain = 0.0;        // ground height amplitude per jump [m]
  int disturb_jump = -1;       // recorded jump whose starting apex is disturbed (-1: none)
  double disturb_dy = 0.0;     // apex height change of that disturbance [m]
  static const models::ParamSpecBinder<AdaptationOptions>& Spec();
};

class AdaptationAnalysis : public analyses::Analysis {
 public:
  explicit AdaptationAnalysis(const AdaptationOptions& o);
  const std::vector<analyses::FieldSpec>& Fields() const override { return fields_; }
  bool KeepsPartialResults() const override { return true; }
  static analyses::AnalysisEntry Entry();

 protected:
  Status Compute(const analyses::PointContext& ctx,
                 const analyses::PointOutput& out) const override;

 private:
  AdaptationOptions o_;
  std::vector<analyses::FieldSpec> fields_;
};

}  // namespace hopstab::sea_leg
