#include "analyses/response.hpp"

#include <cmath>
#include <limits>

#include "analyses/loop_history.hpp"
#include "control/closed_loop.hpp"
#include "control/controller_registry.hpp"

namespace hopstab::analyses {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kDefaultApices = 40;   // apices stored (about 23 s of TSLIP hopping)
constexpr double kDefaultTEnd = 20;  // time-history length [s]
constexpr double kDefaultDt = 0.01;  // time-history sampling step [s]

ParamTable ResponseKeys(const models::ModelEntry& e) {
  ParamTable t = StateKeys(e);
  t.push_back({"n_apex",
               "1",
               double(kDefaultApices),
               1,
               100000,
               true,
               true,
               "apex-to-apex steps simulated and stored",
               {},
               true});
  t.push_back({"t_end", "s", kDefaultTEnd, 0, kInf, false, false,
               "length of the sampled time histories (rounded to a multiple of dt)"});
  t.push_back({"dt", "s", kDefaultDt, 0, kInf, false, false, "time-history sampling step"});
  control::AppendKeys(t, control::ControllerKeys(e));
  return t;
}
}  // namespace

ResponseAnalysis::ResponseAnalysis(const models::Model& probe, const ParamSet& base,
                                   const std::string& file) {
  (void)control::MakeController(base, probe, file);  // validates the controller for this model
  n_apex_ = int(base.Get("n_apex"));
  dt_ = base.Get("dt");
  n_t_ = int(std::lround(base.Get("t_end") / dt_)) + 1;  // t_end rounded to a multiple of dt
  const size_t na = size_t(n_apex_) + 1;
  fields_.push_back({"n_valid_apex", "1", "apices reached, the initial one included", {}});
  fields_.push_back({"apex_t", "s", "time of each apex", {na}, {"apex"}});
  AddComponentFields(fields_, probe.State(), "apex_", "apex-by-apex: ", na, "apex");
  AddComponentFields(fields_, probe.Inputs(), "input_",
                     "input used from apex k: ", size_t(n_apex_), "step");
  fields_.push_back({"n_valid_time", "1", "valid samples of the time histories", {}});
  fields_.push_back({"hist_t", "s", "sample times of the time histories", {size_t(n_t_)}, {"sample"}});
  AddComponentFields(fields_, probe.State(), "hist_", "time history: ", size_t(n_t_), "sample");
}

Status ResponseAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  const control::LoopController lc = control::MakeController(ctx.params, m, "");
  control::ClosedLoopOptions lo;
  lo.n_steps = n_apex_;
  lo.record_times = lo.record_trajectory = true;
  const control::ClosedLoopRun run =
      control::RunClosedLoop(m, lc.get(), InitialState(m, ctx.params), lo);
  const size_t na = size_t(n_apex_) + 1, ns = m.State().size(), ni = m.Inputs().size();
  FieldWriter w(fields_, out);
  w.Scalar(double(run.apex.size()));
  w.Series(run.t, na);
  w.Components(run.apex, ns, na);
  w.Components(run.inputs, ni, size_t(n_apex_));
  // Uniform resampling of the recorded samples (linear between samples), up to the last one.
  const auto& tr = run.traj;
  const double t_last = tr.t.empty() ? 0.0 : tr.t.back();
  int n_valid = 0;
  while (n_valid < n_t_ && n_valid * dt_ <= t_last) ++n_valid;
  w.Scalar(n_valid);
  const FieldSpan times = w.Next(size_t(n_t_));
  for (int i = 0; i < n_t_; ++i) times[size_t(i)] = i * dt_;
  for (size_t c = 0; c < ns; ++c) {
    const FieldSpan o = w.Next(size_t(n_t_));
    int col = -1;
    for (size_t j = 0; j < tr.names.size(); ++j)
      if (tr.names[j] == m.State()[c].name) col = int(j);
    if (col < 0) continue;
    size_t j = 0;
    for (int i = 0; i < n_valid; ++i) {
      const double t = i * dt_;
      while (j + 1 < tr.t.size() && tr.t[j + 1] < t) ++j;
      if (j + 1 >= tr.t.size()) {
        o[size_t(i)] = tr.x[j][col];
        continue;
      }
      const double t0 = tr.t[j], t1 = tr.t[j + 1];
      const double a = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
      o[size_t(i)] = (1 - a) * tr.x[j][col] + a * tr.x[j + 1][col];
    }
  }
  w.Done();
  return run.status;
}

AnalysisEntry ResponseAnalysis::Entry() {
  return {"response",
          "apex-by-apex and sampled time histories after a perturbed initial apex, with an "
          "optional apex controller",
          ResponseKeys,
          [](const ParamSet& base, const models::Model& probe, const std::string& file) {
            return std::unique_ptr<Analysis>(new ResponseAnalysis(probe, base, file));
          },
          {},
          unsigned(models::StandardOutput::kStepTime)};  // the apex times
}

}  // namespace hopstab::analyses
