// `foothold`: foothold placement over a planning horizon (Piovan & Byl, sec. V-C, Figs. 13, 14,
// 18) with control::FootholdPlanner in the loop on the job's model (the plant; the active SLIP).
// At every apex the planner re-plans from the measured (plant) apex and forward position and
// the first planned input is applied to the plant (receding horizon).
// Footholds: first_foothold, then seeded random spacings uniform in [spacing_min, spacing_max]
// (seed = the job's seed and the point index; Fig. 14: (0.3 l0, l0), Fig. 18: [0.6, 1.2] m).
//
// Per step k: the plant's touch-down point and its distance to the nearest foothold, the input,
// the planner's cost and horizon evaluations, the apex its inner model predicted for the step
// (against the plant's: the model error the plan is built on), the step's outcome, and the
// thread CPU time of the decision (CLOCK_THREAD_CPUTIME_ID, so that it means something on a
// loaded machine; `cpu_time = off` leaves it NaN: it is the one field that differs between runs
// of the same job, like aslip_error's timings).
//
// Failures (the plant falls, goes backwards, bottoms out, or the planner finds no feasible
// plan): `on_failure = stop` ends the run there (Fig. 18: the history up to the failure);
// `on_failure = reinit` records the step as failed (foothold_error NaN, step_status = the
// outcome code), re-initialises the plant at the initial apex state (y, xdot keys) at the same
// forward position with a fresh planner state, and goes on, so that long runs (Fig. 14, 10,000
// steps) give a mean over the steps that succeeded and an honest count of the failures. Either
// way the point's status is the FIRST failure's outcome (ok only if no step failed).
#pragma once

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

class FootholdAnalysis : public Analysis {
 public:
  FootholdAnalysis(const models::Model& probe, const ParamSet& base, const std::string& file);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }
  bool KeepsPartialResults() const override { return true; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  int n_ = 0, n_foot_ = 0;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
