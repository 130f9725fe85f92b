#include "analyses/convergence.hpp"

#include <cmath>
#include <limits>

#include "analyses/loop_history.hpp"
#include "control/apex_control.hpp"
#include "control/closed_loop.hpp"
#include "control/controller_registry.hpp"

namespace hopstab::analyses {
namespace {
constexpr int kDefaultSteps = 10;

ParamTable ConvergenceKeys(const models::ModelEntry& e) {
  ParamTable t = StateKeys(e);
  t.push_back({"n_steps",
               "1",
               double(kDefaultSteps),
               1,
               100000,
               true,
               true,
               "apex-to-apex steps simulated and stored",
               {},
               true});
  control::AppendKeys(t, control::ControllerKeys(e));
  control::AppendKeys(t, control::TargetKeys(e));  // the analysis' s_des,0 ...
  control::AppendKeys(t, control::ScaleKeys(e));   // ... and the eq. (14) scales
  return t;
}
}  // namespace

ConvergenceAnalysis::ConvergenceAnalysis(const models::Model& probe, const ParamSet& base,
                                         const std::string& file) {
  (void)control::MakeController(base, probe, file);  // validates the controller for this model
  n_ = int(base.Get("n_steps"));
  const size_t na = size_t(n_) + 1, nd = size_t(n_);
  fields_.push_back({"n_valid", "1", "apices reached, the initial one included", {}});
  AddComponentFields(fields_, probe.State(), "apex_", "apex-by-apex: ", na, "apex");
  AddComponentFields(fields_, probe.State(), "error_", "apex minus s_des,0 (eqs. (15)-(16)): ", na,
                     "apex", true);
  fields_.push_back({"J", "1", "eq. (14) percentage distance of apex k to s_des,0 [%]", {na}, {"apex"}});
  fields_.push_back({"J_final", "1", "J at the last apex reached [%]", {}});
  AddComponentFields(fields_, probe.Inputs(), "input_", "input used from apex k: ", nd, "step");
  AddComponentFields(fields_, probe.State(), "desired_",
                     "desired apex the controller aimed at from apex k: ", nd, "step",
                     true);
  fields_.push_back({"J_predicted",
                     "1",
                     "optimiser's J at decision k (inner model vs the desired apex) [%]",
                     {nd},
                     {"step"}});
  fields_.push_back({"evaluations", "1", "objective evaluations at decision k", {nd}, {"step"}});
}

Status ConvergenceAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  const models::Vec s0 = InitialState(m, ctx.params);
  const models::Vec target = control::TargetApex(m, ctx.params, s0);
  const models::Vec scale = control::Scales(m, ctx.params);
  const control::LoopController lc = control::MakeController(ctx.params, m, "", target);
  control::ClosedLoopOptions o;
  o.n_steps = n_;
  o.record_decisions = true;
  o.desired = lc.desired;
  const control::ClosedLoopRun run = control::RunClosedLoop(m, lc.get(), s0, o);
  const size_t na = size_t(n_) + 1, nd = size_t(n_), ns = m.State().size(), ni = m.Inputs().size();
  std::vector<models::Vec> err;
  std::vector<double> J;
  for (const models::Vec& s : run.apex) {
    err.push_back(s - target);
    J.push_back(control::ApexCost(s, target, scale));
  }
  FieldWriter w(fields_, out);
  w.Scalar(double(run.apex.size()));
  w.Components(run.apex, ns, na);
  w.Components(err, ns, na);
  w.Series(J, na);
  w.Scalar(J.back());
  w.Components(run.inputs, ni, nd);
  w.Components(run.desired, ns, nd);
  w.Series(run.cost, nd);
  w.Series(run.iterations, nd);
  w.Done();
  return run.status;
}

AnalysisEntry ConvergenceAnalysis::Entry() {
  return {"convergence",
          "apex controller histories in the loop (apex states, errors to the target, J of eq. "
          "(14), inputs, desired apex, optimiser cost and evaluations per step)",
          ConvergenceKeys,
          [](const ParamSet& base, const models::Model& probe, const std::string& file) {
            return std::unique_ptr<Analysis>(new ConvergenceAnalysis(probe, base, file));
          }};
}

}  // namespace hopstab::analyses
