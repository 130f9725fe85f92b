#include "analyses/response.hpp"

#include <cmath>
#include <limits>

#include "analyses/loop_history.hpp"
#include "common/errors.hpp"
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
  t.push_back(ParamSpec::Real("n_apex", "1", "apex-to-apex steps simulated and stored")
                  .Default(double(kDefaultApices))
                  .AtLeast(1)
                  .AtMost(100000)
                  .Integer());
  t.push_back(ParamSpec::Real("t_end", "s",
                              "length of the sampled time histories (rounded to a multiple of dt)")
                  .Default(kDefaultTEnd)
                  .Above(0));
  t.push_back(
      ParamSpec::Real("dt", "s", "time-history sampling step").Default(kDefaultDt).Above(0));
  control::AppendKeys(t, control::ControllerKeys(e));
  return t;
}
}  // namespace

ResponseAnalysis::ResponseAnalysis(const models::Model& probe, const ParamSet& base,
                                   const std::string& file) {
  (void)control::MakeController(base, probe, file);  // validates the controller for this model
  n_apex_ = int(base.Get("n_apex"));
  dt_ = base.Get("dt");
  // t_end rounded to a multiple of dt, in floating point first: t_end = 3000 s at dt = 1e-6 s
  // once wrapped an int. The job's size check (jobs::CheckResultSize) refuses long histories
  // over many points; this bound only keeps the count exact.
  const double samples = std::round(base.Get("t_end") / dt_) + 1;
  if (!(samples <= 1e15))
    throw ConfigError(file, "analysis.t_end",
                      "t_end / dt gives more than 1e15 samples per time history; "
                      "make t_end shorter or dt longer");
  n_t_ = size_t(samples);
  const size_t na = size_t(n_apex_) + 1;
  fields_.push_back({"n_valid_apex", "1", "apices reached, the initial one included", {}});
  fields_.push_back({"apex_t", "s", "time of each apex", {na}, {"apex"}});
  AddComponentFields(fields_, probe.State(), "apex_", "apex-by-apex: ", na, "apex");
  AddComponentFields(fields_, probe.Inputs(), "input_", "input used from apex k: ", size_t(n_apex_),
                     "step");
  fields_.push_back({"n_valid_time", "1", "valid samples of the time histories", {}});
  fields_.push_back({"hist_t", "s", "sample times of the time histories", {n_t_}, {"sample"}});
  AddComponentFields(fields_, probe.State(), "hist_", "time history: ", n_t_, "sample");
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
  size_t n_valid = 0;
  while (n_valid < n_t_ && double(n_valid) * dt_ <= t_last) ++n_valid;
  w.Scalar(double(n_valid));
  const FieldSpan times = w.Next(n_t_);
  for (size_t i = 0; i < n_t_; ++i) times[i] = double(i) * dt_;
  for (size_t c = 0; c < ns; ++c) {
    const FieldSpan o = w.Next(n_t_);
    int col = -1;
    for (size_t j = 0; j < tr.names.size(); ++j)
      if (tr.names[j] == m.State()[c].name) col = int(j);
    if (col < 0) continue;
    size_t j = 0;
    for (size_t i = 0; i < n_valid; ++i) {
      const double t = double(i) * dt_;
      while (j + 1 < tr.t.size() && tr.t[j + 1] < t) ++j;
      if (j + 1 >= tr.t.size()) {
        o[i] = tr.x[j][col];
        continue;
      }
      const double t0 = tr.t[j], t1 = tr.t[j + 1];
      const double a = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
      o[i] = (1 - a) * tr.x[j][col] + a * tr.x[j + 1][col];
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
