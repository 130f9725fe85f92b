#include "analyses/robustness.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/cancel.hpp"
#include "control/closed_loop.hpp"
#include "control/controller_registry.hpp"

namespace hopstab::analyses {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

ParamTable RobustnessKeys(const models::ModelEntry& e) {
  ParamTable t = StateKeys(e);
  ParamSpec p;
  p.key = "perturb";
  p.unit = "1";
  p.doc = "section-state component that is perturbed";
  for (const models::Component& c : e.state()) p.choices.push_back(c.name);
  t.push_back(p);
  t.push_back(ParamSpec::Real("direction", "1", "sign of the perturbation (+1 or -1)")
                  .Default(1.0)
                  .AtLeast(-1)
                  .AtMost(1)
                  .Integer());
  ParamSpec c;
  c.key = "criterion";
  c.unit = "1";
  c.doc = "absolute: error below threshold; relative: error below fraction * delta";
  c.choices = {"absolute", "relative"};
  t.push_back(c);
  // Perturbation sizes and limits are in the unit of the perturbed component (written units
  // are checked against it: 5 deg for phi, 5 cm for y).
  t.push_back(
      ParamSpec::Real("threshold", "1", "absolute error limit (in the perturbed component's unit)")
          .Default(0.05)
          .Above(0)
          .UnitOf("perturb"));
  t.push_back(
      ParamSpec::Real("fraction", "1", "relative error limit").Default(0.1).Above(0).Below(1));
  t.push_back(ParamSpec::Real("n_steps", "1", "apex steps allowed")
                  .Default(50)
                  .AtLeast(1)
                  .AtMost(1e6)
                  .Integer());
  t.push_back(
      ParamSpec::Real("hold_steps", "1",
                      "the error must be below the limit at this many apices ending at n_steps")
          .Default(3)
          .AtLeast(1)
          .AtMost(1e6)
          .Integer());
  t.push_back(ParamSpec::Real("delta_start", "1", "first trial perturbation of the bracketing")
                  .Default(0.1)
                  .Above(0)
                  .UnitOf("perturb"));
  t.push_back(
      ParamSpec::Real("delta_cap", "1",
                      "largest perturbation tried (delta_max = delta_cap is reported as capped)")
          .Default(10.0)
          .Above(0)
          .UnitOf("perturb"));
  t.push_back(
      ParamSpec::Real("resolution", "1", "bisection stops when the bracket is narrower than this")
          .Default(1e-3)
          .Above(0)
          .UnitOf("perturb"));
  control::AppendKeys(t, control::ControllerKeys(e));
  return t;
}
}  // namespace

RobustnessAnalysis::RobustnessAnalysis(const models::Model& probe, const ParamSet& base,
                                       const std::string& file) {
  (void)control::MakeController(base, probe, file);  // validates the controller for this model
  const models::Component& c = probe.State()[size_t(base.Get("perturb"))];
  fields_ = {
      {"delta_max", c.unit, "largest tolerated perturbation of " + c.name, {}},
      {"bracket_lo", c.unit, "largest perturbation seen tolerated", {}},
      {"bracket_hi", c.unit, "smallest perturbation seen not tolerated (inf if none)", {}},
      {"capped", "1", "1 if delta_cap itself was tolerated", {}},
      {"evaluations", "1", "closed-loop runs spent", {}},
      {"error_at_limit", c.unit, "largest error over the hold window at bracket_lo", {}},
      {"steps_at_fail", "1", "apices reached at bracket_hi (n_steps if none failed)", {}},
  };
}

Status RobustnessAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  const ParamSet& p = ctx.params;
  const control::LoopController lc = control::MakeController(p, m, "");
  const models::Vec base = InitialState(m, p);
  const int comp = int(p.Get("perturb"));
  const double dir = p.Get("direction") < 0 ? -1.0 : 1.0;
  const bool relative = p.Get("criterion") == 1.0;
  const double thr = p.Get("threshold"), frac = p.Get("fraction");
  const int n_steps = int(p.Get("n_steps"));
  const int hold = std::min(int(p.Get("hold_steps")), n_steps);
  control::ClosedLoopOptions loop;
  loop.n_steps = n_steps;
  const double cap = p.Get("delta_cap"), res = p.Get("resolution");
  int evals = 0;
  // One trial: tolerated?, the hold-window error and the apices reached.
  auto trial = [&](double delta, double* err, int* reached) {
    ++evals;
    *reached = 0;
    *err = std::numeric_limits<double>::quiet_NaN();
    if (cancel::Poll() != Outcome::kOk) return false;  // the point is not a result
    models::Vec s0 = base;
    s0[comp] += dir * delta;
    const control::ClosedLoopRun run = control::RunClosedLoop(m, lc.get(), s0, loop);
    *reached = int(run.apex.size()) - 1;
    *err = std::numeric_limits<double>::quiet_NaN();
    if (!run.status.ok()) return false;
    double e = 0.0;
    for (int k = n_steps - hold + 1; k <= n_steps; ++k)
      e = std::max(e, std::fabs(run.apex[size_t(k)][comp] - base[comp]));
    *err = e;
    return e < (relative ? frac * delta : thr);
  };
  double lo = 0.0, hi = kInf, err_lo = 0.0, e;
  int reached, steps_fail = n_steps;
  double d = std::min(p.Get("delta_start"), cap);
  // Bracket: double until a failure or the cap.
  while (true) {
    if (trial(d, &e, &reached)) {
      lo = d;
      err_lo = e;
      if (d >= cap) break;
      d = std::min(2 * d, cap);
    } else {
      hi = d;
      steps_fail = reached;
      break;
    }
  }
  // Bisect.
  while (std::isfinite(hi) && hi - lo > res) {
    if (const Outcome c = cancel::Poll(); c != Outcome::kOk) return Status::Fail(c, "stopped");
    const double mid = 0.5 * (lo + hi);
    if (trial(mid, &e, &reached)) {
      lo = mid;
      err_lo = e;
    } else {
      hi = mid;
      steps_fail = reached;
    }
  }
  out["delta_max"].Set(lo);
  out["bracket_lo"].Set(lo);
  out["bracket_hi"].Set(hi);
  out["capped"].Set(std::isfinite(hi) ? 0.0 : 1.0);
  out["evaluations"].Set(evals);
  out["error_at_limit"].Set(err_lo);
  out["steps_at_fail"].Set(steps_fail);
  return Status::Ok();
}

AnalysisEntry RobustnessAnalysis::Entry() {
  return {"robustness",
          "largest tolerable perturbation of one apex-state component (bracketing + bisection), "
          "open loop or with an apex controller",
          RobustnessKeys,
          [](const ParamSet& base, const models::Model& probe, const std::string& file) {
            return std::unique_ptr<Analysis>(new RobustnessAnalysis(probe, base, file));
          }};
}

}  // namespace hopstab::analyses
