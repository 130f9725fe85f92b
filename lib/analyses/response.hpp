// `response`: the closed- or open-loop response to a perturbed initial apex (Sharbafi et al.,
// Figs. 4, 5, 7): apex-by-apex section states and inputs, and time histories of the section
// state components sampled on a uniform time grid, as fixed-length arrays with valid counts.
// Generic over the model; an optional apex controller (analysis key `controller`) chooses the
// input at each apex through control::Controller, otherwise the model's nominal input is used.
#pragma once

#include <vector>

#include "analyses/analysis.hpp"
#include "control/controller.hpp"

namespace hopstab::analyses {

// A run of apex-to-apex steps with an optional controller in the loop.
struct ClosedLoopRun {
  Status status;                    // kOk, or the first failure (map or controller)
  std::vector<models::Vec> apex;    // apex 0 (the initial state) .. apex k
  std::vector<models::Vec> inputs;  // input used for step k -> k+1
  std::vector<double> t;            // time of each apex [s] (t[0] = 0)
  models::Trajectory traj;          // continuous samples (times from apex 0), if recorded
};
// Steps until `n_steps` maps are done or one fails. `ctrl` may be null (nominal input).
ClosedLoopRun RunClosedLoop(const models::Model& m, const control::Controller* ctrl,
                            const models::Vec& s0, int n_steps, bool record);

class ResponseAnalysis : public Analysis {
 public:
  ResponseAnalysis(const models::Model& probe, const ParamSet& base, const std::string& file);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }
  Status Run(const PointContext& ctx, double* out) const override;

  static AnalysisEntry Entry();

 private:
  int n_apex_ = 0, n_t_ = 0;
  double dt_ = 0.0;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
