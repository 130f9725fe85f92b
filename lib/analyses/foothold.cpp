#include "analyses/foothold.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>
#include <random>

#include "analyses/field_writer.hpp"
#include "common/cancel.hpp"
#include "common/errors.hpp"
#include "control/foothold_planner.hpp"

namespace hopstab::analyses {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kDefaultSteps = 50;  // Fig. 18
constexpr int kMaxHorizon = 20;    // upper bound of the horizon key
enum OnFailure { kStop = 0, kReinit = 1 };

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + double(ts.tv_nsec) * 1e-9;
}

ParamTable FootholdKeys(const models::ModelEntry& e) {
  ParamTable t = StateKeys(e);
  t.push_back(ParamSpec::Real("n_steps", "1",
                              "apex-to-apex steps simulated (a grid axis over it must not exceed "
                              "the [analysis] value, which sets the field sizes)")
                  .Default(double(kDefaultSteps))
                  .AtLeast(1)
                  .AtMost(1e6)
                  .Integer());
  t.push_back(ParamSpec::Real("horizon", "1", "planning horizon N (Fig. 18: 4)")
                  .Default(4)
                  .AtLeast(1)
                  .AtMost(kMaxHorizon)
                  .Integer());
  t.push_back(
      ParamSpec::Real("w_y", "1", "eq. (17) height weight (Fig. 18: 0.8)").Default(0.8).AtLeast(0));
  t.push_back(
      ParamSpec::Real("w_xdot", "1", "eq. (17) speed weight (Fig. 18: 1)").Default(1.0).AtLeast(0));
  t.push_back(
      ParamSpec::Real("y_des", "m", "desired apex height (Fig. 18: 1.4 m)").Default(1.4).Above(0));
  t.push_back(
      ParamSpec::Real("first_foothold", "m", "first allowed foothold, from the initial apex x = 0")
          .Default(0.6)
          .AtMost(kInf));
  t.push_back(
      ParamSpec::Real("spacing_min", "m", "foothold spacing lower bound").Default(0.6).Above(0));
  t.push_back(
      ParamSpec::Real("spacing_max", "m", "foothold spacing upper bound").Default(1.2).Above(0));
  t.push_back(
      ParamSpec::Real("max_step_length", "m",
                      "footholds are laid out to (n_steps + horizon + 1) times this from x = 0")
          .Default(4.0)
          .Above(0));
  ParamSpec of;
  of.key = "on_failure";
  of.unit = "";
  of.doc =
      "a failed step (plant or planner): stop the run, or reinit (record it, restart from the "
      "initial apex state at the same forward position, go on)";
  of.choices = {"stop", "reinit"};
  t.push_back(of);
  ParamSpec ct;
  ct.key = "cpu_time";
  ct.unit = "";
  ct.doc =
      "on: record the thread CPU time of each decision (differs between runs); off: leave the "
      "cpu_time fields NaN (bit-identical results)";
  ct.choices = {"on", "off"};
  t.push_back(ct);
  for (const models::Component& c : e.state()) {
    t.push_back(ParamSpec::Real(
                    "plan_" + c.name + "_min", c.unit,
                    "lowest " + c.name + " a planned apex may have without penalty (-inf: none)")
                    .Default(-kInf)
                    .AtMost(kInf));
    t.push_back(ParamSpec::Real(
                    "plan_" + c.name + "_max", c.unit,
                    "highest " + c.name + " a planned apex may have without penalty (+inf: none)")
                    .Default(kInf)
                    .AtMost(kInf));
  }
  t.push_back(
      ParamSpec::Real("plan_bound_weight", "1",
                      "weight of the squared distance of a planned apex outside the plan_* box")
          .Default(100.0)
          .AtLeast(0));
  for (const ParamSpec& p : control::ApexControlOptions::Table(e.state())) t.push_back(p);
  return t;
}

std::vector<double> Footholds(const ParamSet& p, int count, std::uint64_t seed,
                              std::uint64_t index) {
  std::seed_seq seq{std::uint32_t(seed), std::uint32_t(seed >> 32), std::uint32_t(index),
                    std::uint32_t(index >> 32)};
  std::mt19937_64 rng(seq);
  const double a = p.Get("spacing_min"), b = p.Get("spacing_max");
  std::vector<double> f{p.Get("first_foothold")};
  for (int i = 1; i < count; ++i) {
    const double u01 = double(rng() >> 11) * 0x1.0p-53;  // portable uniform in [0, 1)
    f.push_back(f.back() + a + (b - a) * u01);
  }
  return f;
}

control::FootholdOptions Options(const ParamSet& p, const models::Model& m,
                                 const std::string& file) {
  control::FootholdOptions o;
  o.apex = control::ApexControlOptions::FromParams(p, m, file);
  o.horizon = int(p.Get("horizon"));
  o.w_y = p.Get("w_y");
  o.w_xdot = p.Get("w_xdot");
  o.y_des = p.Get("y_des");
  const auto& st = m.State();
  o.state_lower = models::Vec(long(st.size()));
  o.state_upper = models::Vec(long(st.size()));
  for (size_t c = 0; c < st.size(); ++c) {
    o.state_lower[long(c)] = p.Get("plan_" + st[c].name + "_min");
    o.state_upper[long(c)] = p.Get("plan_" + st[c].name + "_max");
  }
  o.w_bound = p.Get("plan_bound_weight");
  return o;
}
}  // namespace

FootholdAnalysis::FootholdAnalysis(const models::Model& probe, const ParamSet& base,
                                   const std::string& file) {
  control::FootholdPlanner check(Options(base, probe, file), probe, file);  // validates
  n_ = int(base.Get("n_steps"));
  // Footholds out to (n + N_max + 1) maximal steps (N_max: the horizon key's upper bound, so
  // that a grid over the horizon is covered).
  const double reach = double(n_ + kMaxHorizon + 1) * base.Get("max_step_length");
  // In floating point first: a tiny spacing_min would wrap an int (issue 18); the job's size
  // check (jobs::CheckResultSize) refuses what does not fit in memory.
  const double feet = std::ceil(reach / base.Get("spacing_min")) + 2;
  if (!(feet <= 1e9))
    throw ConfigError(file, "analysis.spacing_min",
                      "gives more than 1e9 footholds per point (the terrain out to " +
                          std::to_string(reach) + " m); make it larger");
  n_foot_ = int(feet);
  const size_t na = size_t(n_) + 1, nd = size_t(n_);
  auto scalar = [this](const char* n, const char* u, const char* d) {
    fields_.push_back({n, u, d, {}});
  };
  scalar("n_valid", "1", "apices reached before the first failure, the initial one included");
  scalar("n_ok", "1", "steps that succeeded");
  scalar("n_failures", "1", "steps that failed (on_failure = reinit: each one re-initialised)");
  scalar("first_failure", "1", "index k of the first failed step (NaN: none)");
  scalar("mean_error", "m", "mean foothold error over the steps that succeeded");
  scalar("mean_evaluations", "1", "mean horizon evaluations per decision");
  // CPU times vary between runs: stored under /timings, outside the result's identity.
  fields_.push_back({"mean_cpu_time",
                     "s",
                     "mean thread CPU time per decision (cpu_time = on)",
                     {},
                     {},
                     {},
                     true});
  fields_.push_back(
      {"foothold_error", "m", "distance of step k's foot to the nearest foothold", {nd}, {"step"}});
  fields_.push_back({"foot_x", "m", "touch-down foot position of step k", {nd}, {"step"}});
  fields_.push_back({"step_status",
                     "1",
                     "outcome code of step k (0 ok; plant or planner failure)",
                     {nd},
                     {"step"}});
  fields_.push_back(
      {"apex_x", "m", "forward position of the apex step k starts from", {na}, {"apex"}});
  for (const models::Component& c : probe.State())
    fields_.push_back(
        {"apex_" + c.name,
         c.unit,
         "apex step k starts from (after a failure: the re-initialised one): " + c.doc,
         {na},
         {"apex"}});
  for (const models::Component& c : probe.Inputs())
    fields_.push_back(
        {"input_" + c.name, c.unit, "input chosen at apex k: " + c.doc, {nd}, {"step"}});
  for (const models::Component& c : probe.State())
    fields_.push_back({"predicted_" + c.name,
                       c.unit,
                       "next apex the planner's inner map predicts for input k: " + c.doc,
                       {nd},
                       {"step"}});
  fields_.push_back(
      {"plan_cost", "m^2", "eq. (17) J_N^f of the plan chosen at apex k", {nd}, {"step"}});
  fields_.push_back({"evaluations", "1", "horizon evaluations at decision k", {nd}, {"step"}});
  fields_.push_back({"cpu_time", "s", "thread CPU time of decision k", {nd}, {"step"}, {}, true});
  fields_.push_back(
      {"footholds", "m", "allowed foothold positions", {size_t(n_foot_)}, {"foothold"}});
}

Status FootholdAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  control::FootholdOptions o = Options(ctx.params, m, "");
  o.footholds = Footholds(ctx.params, n_foot_, ctx.seed, ctx.point_index);
  const std::vector<double> feet = o.footholds;
  const control::MapView inner(m, o.apex.inner);
  const control::FootholdPlanner planner(std::move(o), m, "");
  const bool reinit = int(ctx.params.Get("on_failure")) == kReinit;
  const bool timed = int(ctx.params.Get("cpu_time")) == 0;
  const size_t na = size_t(n_) + 1, nd = size_t(n_), ns = m.State().size(), ni = m.Inputs().size();
  const models::Vec s0 = InitialState(m, ctx.params);
  std::vector<models::Vec> apex{s0}, inputs, predicted;
  std::vector<double> ax{0.0}, fx, err, code, cost, evals, cpu;
  control::ControllerState st = planner.Start(m, s0);
  Status first = Status::Ok();
  int n_valid = 1, n_fail = 0, first_fail = -1;
  const int n_run = int(ctx.params.Get("n_steps"));
  if (n_run > n_) return Status::Fail(Outcome::kInvalidPoint, "n_steps above the [analysis] value");
  for (int k = 0; k < n_run; ++k) {
    // A stop request or the point's cap (common/cancel.hpp): the point is not a result.
    if (const Outcome c = cancel::Poll(); c != Outcome::kOk) return Status::Fail(c, "stopped");
    models::Vec u = models::Vec::Constant(long(ni), kNaN);
    control::DecisionInfo info;
    st.step = k;
    const double c0 = timed ? ThreadCpuSeconds() : 0.0;
    Status status = planner.Decide(m, apex.back(), st, &u, &info);
    cpu.push_back(timed ? ThreadCpuSeconds() - c0 : kNaN);
    cost.push_back(info.cost);
    evals.push_back(info.iterations);
    models::MapResult r;
    if (status.ok()) {
      const models::MapResult pr = inner.Map(apex.back(), u);
      predicted.push_back(pr.status.ok() ? pr.next : models::Vec::Constant(long(ns), kNaN));
      r = m.Map(apex.back(), u);
      status = r.status;
    } else {
      predicted.push_back(models::Vec::Constant(long(ns), kNaN));
    }
    inputs.push_back(u);
    code.push_back(double(int(status.code)));
    if (status.ok()) {
      const double f = planner.FootX(ax.back(), apex.back(), u, r.td_time);
      fx.push_back(f);
      err.push_back(planner.NearestDistance(f));
      control::FootholdPlanner::Advance(st, r.step_length);
      ax.push_back(ax.back() + r.step_length);
      apex.push_back(r.next);
      if (n_fail == 0) ++n_valid;
      continue;
    }
    fx.push_back(kNaN);
    err.push_back(kNaN);
    if (n_fail++ == 0) {
      first = status;
      first_fail = k;
    }
    if (!reinit) break;
    // Re-initialise: the initial apex state at the same forward position, a fresh plan.
    st = planner.Start(m, s0);
    control::FootholdPlanner::Advance(st, ax.back());
    ax.push_back(ax.back());
    apex.push_back(s0);
  }
  double sum = 0, sum_ev = 0, sum_cpu = 0;
  int n_ok = 0;
  for (size_t k = 0; k < err.size(); ++k) {
    sum_ev += evals[k];
    sum_cpu += cpu[k];
    if (code[k] == 0) {
      sum += err[k];
      ++n_ok;
    }
  }
  const double steps = double(err.size());
  FieldWriter w(fields_, out);
  w.Scalar(double(n_valid));
  w.Scalar(double(n_ok));
  w.Scalar(double(n_fail));
  w.Scalar(first_fail < 0 ? kNaN : double(first_fail));
  w.Scalar(n_ok ? sum / n_ok : kNaN);
  w.Scalar(steps > 0 ? sum_ev / steps : kNaN);
  w.Scalar(steps > 0 ? sum_cpu / steps : kNaN);
  w.Series(err, nd);
  w.Series(fx, nd);
  w.Series(code, nd);
  w.Series(ax, na);
  w.Components(apex, ns, na);
  w.Components(inputs, ni, nd);
  w.Components(predicted, ns, nd);
  w.Series(cost, nd);
  w.Series(evals, nd);
  w.Series(cpu, nd);
  w.Series(feet, size_t(n_foot_));
  w.Done();
  return first;
}

AnalysisEntry FootholdAnalysis::Entry() {
  return {
      "foothold",
      "foothold placement over a planning horizon N (eq. (17)) on seeded random footholds, "
      "re-planned at every apex from the plant's state: foothold errors, apex states, "
      "inner-model predictions, planner evaluations and CPU time per step, failures",
      FootholdKeys,
      [](const ParamSet& base, const models::Model& probe, const std::string& file) {
        return std::unique_ptr<Analysis>(new FootholdAnalysis(probe, base, file));
      },
      models::Capability::kFootPlacement,
      unsigned(models::StandardOutput::kTdTime) | unsigned(models::StandardOutput::kStepLength)};
}

}  // namespace hopstab::analyses
