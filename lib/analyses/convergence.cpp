#include "analyses/convergence.hpp"

#include <cmath>
#include <limits>

#include "common/errors.hpp"
#include "control/apex_control.hpp"

namespace hopstab::analyses {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kDefaultSteps = 10;
constexpr double kPaperSigma = 0.8;  // sec. V-B, Fig. 11

enum ControllerKind { kNone = 0, kApex = 1, kAdaptive = 2 };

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
  for (const ParamSpec& p : LoopControllerKeys(e)) t.push_back(p);
  return t;
}
}  // namespace

ParamTable LoopControllerKeys(const models::ModelEntry& e) {
  ParamTable t;
  ParamSpec c;
  c.key = "controller";
  c.unit = "";
  c.doc =
      "apex controller in the loop: none (nominal input), apex (one-step apex control, sec. "
      "V-A) or adaptive (apex control with the desired-apex update of eqs. (15)-(16))";
  c.choices = {"none", "apex", "adaptive"};
  t.push_back(c);
  ParamSpec tg;
  tg.key = "target";
  tg.unit = "";
  tg.doc = "s_des,0: the initial apex (initial) or the target_<component> keys (given)";
  tg.choices = {"initial", "given"};
  t.push_back(tg);
  for (const models::Component& s : e.state)
    t.push_back({"target_" + s.name, s.unit, 0.0, -kInf, kInf, true, true,
                 "desired apex (target = given): " + s.doc});
  for (const models::Component& s : e.state)
    t.push_back({"sigma_" + s.name, "1", kPaperSigma, 0, 1, true, false,
                 "adaptive gain of eqs. (15)-(16) for " + s.name + " (paper: 0.8)"});
  for (const ParamSpec& p : control::ApexControlOptions::Table(e.state)) t.push_back(p);
  return t;
}

models::Vec LoopTarget(const models::Model& m, const ParamSet& p, const models::Vec& s0) {
  if (int(p.Get("target")) == 0) return s0;
  models::Vec t(s0.size());
  for (size_t c = 0; c < m.State().size(); ++c) t[c] = p.Get("target_" + m.State()[c].name);
  return t;
}

models::Vec LoopScales(const models::Model& m, const ParamSet& p) {
  models::Vec s(m.State().size());
  for (size_t c = 0; c < m.State().size(); ++c) s[c] = p.Get("scale_" + m.State()[c].name);
  return s;
}

std::unique_ptr<control::Controller> MakeLoopController(const ParamSet& p,
                                                        const models::Model& probe,
                                                        const std::string& file,
                                                        const models::Vec& target) {
  const int kind = int(p.Get("controller"));
  if (kind == kNone) return nullptr;
  control::ApexControlOptions o = control::ApexControlOptions::FromParams(p, probe, file);
  models::Vec sigma;
  if (kind == kAdaptive) {
    sigma.resize(probe.State().size());
    for (size_t c = 0; c < probe.State().size(); ++c)
      sigma[c] = p.Get("sigma_" + probe.State()[c].name);
  }
  return std::make_unique<control::ApexController>(std::move(o), target, sigma);
}

ControlledRun RunControlled(
    const models::Model& plant, const control::Controller* ctrl, const models::Vec& s0, int n_steps,
    const models::Vec* first_offset,
    const std::function<void(const models::Vec& s_true, models::Vec& u)>& replan,
    const StepDisturbance* per_step) {
  ControlledRun run;
  const int ns = int(s0.size());
  control::ControllerState st;
  if (ctrl) st = ctrl->Start(plant, s0);
  models::Vec s = s0;
  run.apex.push_back(first_offset ? models::Vec(s0 + *first_offset) : s0);
  for (int k = 0; k < n_steps; ++k) {
    models::Vec u = plant.NominalInput();
    control::DecisionInfo info;
    info.cost = kNaN;
    models::Vec des = models::Vec::Constant(ns, kNaN);
    if (ctrl) {
      st.step = k;
      const models::Vec seen = per_step ? models::Vec(s + per_step->believed[size_t(k)]) : s;
      Status ds = ctrl->Decide(plant, seen, st, &u, &info);
      if (st.memory.size() >= 2 * ns) des = st.memory.segment(ns, ns);
      if (!ds.ok()) {
        run.status = ds;
        return run;
      }
    }
    if (per_step) {
      s += per_step->actual[size_t(k)];
      if (replan) replan(s, u);
    } else if (k == 0 && first_offset) {
      s += *first_offset;
      if (replan) replan(s, u);
    }
    models::MapResult r = plant.Map(s, u);
    run.inputs.push_back(u);
    run.desired.push_back(des);
    run.predicted.push_back(info.cost);
    run.evals.push_back(info.iterations);
    if (!r.status.ok()) {
      run.status = r.status;
      return run;
    }
    s = r.next;
    run.apex.push_back(s);
  }
  run.status = Status::Ok();
  return run;
}

ConvergenceAnalysis::ConvergenceAnalysis(const models::Model& probe, const ParamSet& base,
                                         const std::string& file) {
  (void)MakeLoopController(base, probe, file);  // validates the controller for this model
  n_ = int(base.Get("n_steps"));
  const size_t na = size_t(n_) + 1, nd = size_t(n_);
  fields_.push_back({"n_valid", "1", "apices reached, the initial one included", {}});
  for (const models::Component& c : probe.State())
    fields_.push_back({"apex_" + c.name, c.unit, "apex-by-apex: " + c.doc, {na}});
  for (const models::Component& c : probe.State())
    fields_.push_back(
        {"error_" + c.name, c.unit, "apex minus s_des,0 (eqs. (15)-(16)): " + c.name, {na}});
  fields_.push_back({"J", "1", "eq. (14) percentage distance of apex k to s_des,0 [%]", {na}});
  fields_.push_back({"J_final", "1", "J at the last apex reached [%]", {}});
  for (const models::Component& c : probe.Inputs())
    fields_.push_back({"input_" + c.name, c.unit, "input used from apex k: " + c.doc, {nd}});
  for (const models::Component& c : probe.State())
    fields_.push_back({"desired_" + c.name,
                       c.unit,
                       "desired apex the controller aimed at from apex k: " + c.name,
                       {nd}});
  fields_.push_back({"J_predicted",
                     "1",
                     "optimiser's J at decision k (inner model vs the desired apex) [%]",
                     {nd}});
  fields_.push_back({"evaluations", "1", "objective evaluations at decision k", {nd}});
}

Status ConvergenceAnalysis::Run(const PointContext& ctx, double* out) const {
  const models::Model& m = ctx.model;
  const models::Vec s0 = InitialState(m, ctx.params);
  const models::Vec target = LoopTarget(m, ctx.params, s0);
  const models::Vec scale = LoopScales(m, ctx.params);
  auto ctrl = MakeLoopController(ctx.params, m, "", target);
  const ControlledRun run = RunControlled(m, ctrl.get(), s0, n_);
  const size_t na = size_t(n_) + 1, nd = size_t(n_), ns = m.State().size(), ni = m.Inputs().size();
  double* o = out;
  *o++ = double(run.apex.size());
  for (size_t c = 0; c < ns; ++c, o += na)
    for (size_t k = 0; k < run.apex.size(); ++k) o[k] = run.apex[k][c];
  for (size_t c = 0; c < ns; ++c, o += na)
    for (size_t k = 0; k < run.apex.size(); ++k) o[k] = run.apex[k][c] - target[c];
  for (size_t k = 0; k < run.apex.size(); ++k) o[k] = control::ApexCost(run.apex[k], target, scale);
  o += na;
  *o++ = control::ApexCost(run.apex.back(), target, scale);
  for (size_t c = 0; c < ni; ++c, o += nd)
    for (size_t k = 0; k < run.inputs.size(); ++k) o[k] = run.inputs[k][c];
  for (size_t c = 0; c < ns; ++c, o += nd)
    for (size_t k = 0; k < run.desired.size(); ++k) o[k] = run.desired[k][c];
  for (size_t k = 0; k < run.predicted.size(); ++k) o[k] = run.predicted[k];
  o += nd;
  for (size_t k = 0; k < run.evals.size(); ++k) o[k] = run.evals[k];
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
