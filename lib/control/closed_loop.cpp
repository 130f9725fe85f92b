#include "control/closed_loop.hpp"

#include <limits>

#include "common/cancel.hpp"

namespace hopstab::control {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

ClosedLoopRun RunClosedLoop(const models::Model& plant, const Controller* ctrl, const Vec& s0,
                            const ClosedLoopOptions& o) {
  ClosedLoopRun run;
  const int ns = int(s0.size());
  if (o.record_times) run.t.push_back(0.0);
  ControllerState st;
  if (ctrl) st = ctrl->Start(plant, s0);
  Vec s = s0;
  run.apex.push_back(o.first_offset ? Vec(s0 + *o.first_offset) : s0);
  double t_apex = 0.0;  // time of the current apex
  for (int k = 0; k < o.n_steps; ++k) {
    // A stop request or the point's cap (common/cancel.hpp) ends the run between steps.
    if (const Outcome c = cancel::Poll(); c != Outcome::kOk) {
      run.status = Status::Fail(c, "closed loop stopped");
      return run;
    }
    Vec u = plant.NominalInput();
    DecisionInfo info;
    info.cost = kNaN;
    Vec des = Vec::Constant(ns, kNaN);
    if (ctrl) {
      st.step = k;
      const Vec seen = o.per_step ? Vec(s + o.per_step->believed[size_t(k)]) : s;
      Status ds = ctrl->Decide(plant, seen, st, &u, &info);
      if (!ds.ok()) {
        run.status = ds;
        return run;
      }
      if (o.desired) des = o.desired(st);
    }
    if (o.per_step) {
      s += o.per_step->actual[size_t(k)];
      if (o.replan) o.replan(s, u);
    } else if (k == 0 && o.first_offset) {
      s += *o.first_offset;
      if (o.replan) o.replan(s, u);
    }
    models::Trajectory tr;
    const models::MapResult r = plant.Map(s, u, o.record_trajectory ? &tr : nullptr);
    // The step was attempted: its input (and what it produced) is recorded even if it failed.
    run.inputs.push_back(u);
    if (o.record_decisions) {
      run.desired.push_back(des);
      run.cost.push_back(info.cost);
      run.iterations.push_back(info.iterations);
    }
    if (o.record_trajectory) {
      if (run.traj.names.empty()) run.traj.names = tr.names;
      for (size_t i = 0; i < tr.t.size(); ++i) {
        run.traj.t.push_back(t_apex + tr.t[i]);
        run.traj.x.push_back(tr.x[i]);
        run.traj.domain.push_back(tr.domain[i]);
      }
    }
    if (!r.status.ok()) {
      run.status = r.status;
      return run;
    }
    t_apex += r.step_time;  // NaN for a model that does not report it
    if (o.record_times) run.t.push_back(t_apex);
    s = r.next;
    run.apex.push_back(s);
  }
  run.status = Status::Ok();
  return run;
}

}  // namespace hopstab::control
