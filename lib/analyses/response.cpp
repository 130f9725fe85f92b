#include "analyses/response.hpp"

#include <cmath>
#include <limits>

#include "analyses/vpp_control.hpp"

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
  for (const ParamSpec& p : ControllerKeys()) t.push_back(p);
  return t;
}
}  // namespace

ClosedLoopRun RunClosedLoop(const models::Model& m, const control::Controller* ctrl,
                            const models::Vec& s0, int n_steps, bool record) {
  ClosedLoopRun run;
  run.apex.push_back(s0);
  run.t.push_back(0.0);
  control::ControllerState st;
  if (ctrl) st = ctrl->Start(m, s0);
  models::Vec s = s0;
  for (int k = 0; k < n_steps; ++k) {
    models::Vec u = m.NominalInput();
    if (ctrl) {
      st.step = k;
      Status ds = ctrl->Decide(m, s, st, &u, nullptr);
      if (!ds.ok()) {
        run.status = ds;
        return run;
      }
    }
    models::Trajectory tr;
    models::MapResult r = m.Map(s, u, record ? &tr : nullptr);
    if (record) {
      if (run.traj.names.empty()) run.traj.names = tr.names;
      for (size_t i = 0; i < tr.t.size(); ++i) {
        run.traj.t.push_back(run.t.back() + tr.t[i]);
        run.traj.x.push_back(tr.x[i]);
        run.traj.domain.push_back(tr.domain[i]);
      }
    }
    if (!r.status.ok()) {
      run.status = r.status;
      return run;
    }
    // Apex-to-apex time from the model's "step_time" extra (NaN if the model has none).
    double step_t = std::numeric_limits<double>::quiet_NaN();
    for (size_t i = 0; i < m.Extras().size(); ++i)
      if (m.Extras()[i].name == "step_time") step_t = r.extras[i];
    run.inputs.push_back(u);
    run.apex.push_back(r.next);
    run.t.push_back(run.t.back() + step_t);
    s = r.next;
  }
  run.status = Status::Ok();
  return run;
}

ResponseAnalysis::ResponseAnalysis(const models::Model& probe, const ParamSet& base,
                                   const std::string& file) {
  (void)MakeController(base, probe, file);  // validates the controller choice for this model
  n_apex_ = int(base.Get("n_apex"));
  dt_ = base.Get("dt");
  n_t_ = int(std::lround(base.Get("t_end") / dt_)) + 1;  // t_end rounded to a multiple of dt
  const size_t na = size_t(n_apex_) + 1;
  fields_.push_back({"n_valid_apex", "1", "apices reached, the initial one included", {}});
  fields_.push_back({"apex_t", "s", "time of each apex", {na}});
  for (const models::Component& c : probe.State())
    fields_.push_back({"apex_" + c.name, c.unit, "apex-by-apex: " + c.doc, {na}});
  for (const models::Component& c : probe.Inputs())
    fields_.push_back(
        {"input_" + c.name, c.unit, "input used from apex k: " + c.doc, {size_t(n_apex_)}});
  fields_.push_back({"n_valid_time", "1", "valid samples of the time histories", {}});
  fields_.push_back({"hist_t", "s", "sample times of the time histories", {size_t(n_t_)}});
  for (const models::Component& c : probe.State())
    fields_.push_back({"hist_" + c.name, c.unit, "time history: " + c.doc, {size_t(n_t_)}});
}

Status ResponseAnalysis::Run(const PointContext& ctx, double* out) const {
  const models::Model& m = ctx.model;
  auto ctrl = MakeController(ctx.params, m, "");
  ClosedLoopRun run = RunClosedLoop(m, ctrl.get(), InitialState(m, ctx.params), n_apex_, true);
  const size_t na = size_t(n_apex_) + 1, ns = m.State().size(), ni = m.Inputs().size();
  double* o = out;
  *o++ = double(run.apex.size());
  for (size_t k = 0; k < run.t.size(); ++k) o[k] = run.t[k];
  o += na;
  for (size_t c = 0; c < ns; ++c, o += na)
    for (size_t k = 0; k < run.apex.size(); ++k) o[k] = run.apex[k][c];
  for (size_t c = 0; c < ni; ++c, o += n_apex_)
    for (size_t k = 0; k < run.inputs.size(); ++k) o[k] = run.inputs[k][c];
  // Uniform resampling of the recorded samples (linear between samples), up to the last one.
  const auto& tr = run.traj;
  const double t_last = tr.t.empty() ? 0.0 : tr.t.back();
  int n_valid = 0;
  while (n_valid < n_t_ && n_valid * dt_ <= t_last) ++n_valid;
  *o++ = n_valid;
  for (int i = 0; i < n_t_; ++i) o[i] = i * dt_;
  o += n_t_;
  for (size_t c = 0; c < ns; ++c, o += n_t_) {
    int col = -1;
    for (size_t j = 0; j < tr.names.size(); ++j)
      if (tr.names[j] == m.State()[c].name) col = int(j);
    if (col < 0) continue;
    size_t j = 0;
    for (int i = 0; i < n_valid; ++i) {
      const double t = i * dt_;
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
  return run.status;
}

AnalysisEntry ResponseAnalysis::Entry() {
  return {"response",
          "apex-by-apex and sampled time histories after a perturbed initial apex, with an "
          "optional apex controller",
          ResponseKeys,
          [](const ParamSet& base, const models::Model& probe, const std::string& file) {
            return std::unique_ptr<Analysis>(new ResponseAnalysis(probe, base, file));
          }};
}

}  // namespace hopstab::analyses
