#include "analyses/foothold.hpp"

#include <cmath>
#include <limits>
#include <random>

#include "control/foothold_planner.hpp"

namespace hopstab::analyses {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kDefaultSteps = 50;  // Fig. 18

ParamTable FootholdKeys(const models::ModelEntry& e) {
  ParamTable t = StateKeys(e);
  t.push_back({"n_steps",
               "1",
               double(kDefaultSteps),
               1,
               1e6,
               true,
               true,
               "apex-to-apex steps simulated",
               {},
               true});
  t.push_back({"horizon", "1", 4, 1, 20, true, true, "planning horizon N (Fig. 18: 4)", {}, true});
  t.push_back({"w_y", "1", 0.8, 0, kInf, true, false, "eq. (17) height weight (Fig. 18: 0.8)"});
  t.push_back({"w_xdot", "1", 1.0, 0, kInf, true, false, "eq. (17) speed weight (Fig. 18: 1)"});
  t.push_back({"y_des", "m", 1.4, 0, kInf, false, false, "desired apex height (Fig. 18: 1.4 m)"});
  t.push_back({"first_foothold", "m", 0.6, -kInf, kInf, true, true,
               "first allowed foothold, from the initial apex x = 0"});
  t.push_back({"spacing_min", "m", 0.6, 0, kInf, false, false, "foothold spacing lower bound"});
  t.push_back({"spacing_max", "m", 1.2, 0, kInf, false, false, "foothold spacing upper bound"});
  for (const ParamSpec& p : control::ApexControlOptions::Table(e.state)) t.push_back(p);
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
  return o;
}
}  // namespace

FootholdAnalysis::FootholdAnalysis(const models::Model& probe, const ParamSet& base,
                                   const std::string& file) {
  control::FootholdPlanner check(Options(base, probe, file), probe, file);  // validates
  n_ = int(base.Get("n_steps"));
  // Enough footholds for steps up to 10 spacings long.
  n_foot_ = 10 * (n_ + int(base.Get("horizon"))) + 2;
  const size_t na = size_t(n_) + 1, nd = size_t(n_);
  fields_.push_back({"n_valid", "1", "apices reached, the initial one included", {}});
  fields_.push_back({"mean_error", "m", "mean foothold error over the steps done", {}});
  fields_.push_back(
      {"foothold_error", "m", "distance of step k's foot to the nearest foothold", {nd}});
  fields_.push_back({"foot_x", "m", "touch-down foot position of step k", {nd}});
  fields_.push_back({"apex_x", "m", "apex forward position", {na}});
  for (const models::Component& c : probe.State())
    fields_.push_back({"apex_" + c.name, c.unit, "apex-by-apex: " + c.doc, {na}});
  for (const models::Component& c : probe.Inputs())
    fields_.push_back({"input_" + c.name, c.unit, "input used from apex k: " + c.doc, {nd}});
  fields_.push_back({"plan_cost", "m^2", "eq. (17) J_N^f of the plan chosen at apex k", {nd}});
  fields_.push_back({"evaluations", "1", "horizon evaluations at decision k", {nd}});
  fields_.push_back({"footholds", "m", "allowed foothold positions", {size_t(n_foot_)}});
}

Status FootholdAnalysis::Run(const PointContext& ctx, double* out) const {
  const models::Model& m = ctx.model;
  control::FootholdOptions o = Options(ctx.params, m, "");
  o.footholds = Footholds(ctx.params, n_foot_, ctx.seed, ctx.point_index);
  const std::vector<double> feet = o.footholds;
  const control::FootholdPlanner planner(std::move(o), m, "");
  int td = -1, sl = -1;
  for (size_t i = 0; i < m.Extras().size(); ++i) {
    if (m.Extras()[i].name == "td_time") td = int(i);
    if (m.Extras()[i].name == "step_length") sl = int(i);
  }
  const size_t na = size_t(n_) + 1, nd = size_t(n_), ns = m.State().size(), ni = m.Inputs().size();
  std::vector<models::Vec> apex{InitialState(m, ctx.params)}, inputs;
  std::vector<double> ax{0.0}, fx, err, cost, evals;
  control::ControllerState st = planner.Start(m, apex[0]);
  Status status = Status::Ok();
  for (int k = 0; k < n_; ++k) {
    models::Vec u;
    control::DecisionInfo info;
    st.step = k;
    status = planner.Decide(m, apex.back(), st, &u, &info);
    if (!status.ok()) break;
    const models::MapResult r = m.Map(apex.back(), u);
    if (!r.status.ok()) {
      status = r.status;
      break;
    }
    const double f = planner.FootX(ax.back(), apex.back(), u, r.extras[td]);
    fx.push_back(f);
    err.push_back(planner.NearestDistance(f));
    inputs.push_back(u);
    cost.push_back(info.cost);
    evals.push_back(info.iterations);
    control::FootholdPlanner::Advance(st, r.extras[sl]);
    ax.push_back(ax.back() + r.extras[sl]);
    apex.push_back(r.next);
  }
  double* p = out;
  *p++ = double(apex.size());
  double sum = 0;
  for (double e : err) sum += e;
  *p++ = err.empty() ? std::nan("") : sum / double(err.size());
  std::copy(err.begin(), err.end(), p);
  p += nd;
  std::copy(fx.begin(), fx.end(), p);
  p += nd;
  std::copy(ax.begin(), ax.end(), p);
  p += na;
  for (size_t c = 0; c < ns; ++c, p += na)
    for (size_t k = 0; k < apex.size(); ++k) p[k] = apex[k][c];
  for (size_t c = 0; c < ni; ++c, p += nd)
    for (size_t k = 0; k < inputs.size(); ++k) p[k] = inputs[k][c];
  std::copy(cost.begin(), cost.end(), p);
  p += nd;
  std::copy(evals.begin(), evals.end(), p);
  p += nd;
  std::copy(feet.begin(), feet.end(), p);
  return status;
}

AnalysisEntry FootholdAnalysis::Entry() {
  return {"foothold",
          "foothold placement over a planning horizon N (eq. (17)) on seeded random footholds: "
          "foothold errors, apex states, planner evaluations per step",
          FootholdKeys,
          [](const ParamSet& base, const models::Model& probe, const std::string& file) {
            return std::unique_ptr<Analysis>(new FootholdAnalysis(probe, base, file));
          }};
}

}  // namespace hopstab::analyses
