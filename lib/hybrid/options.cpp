#include "hybrid/options.hpp"

#include <limits>

namespace hopstab::hybrid {

const ParamSpecBinder<IntegratorOptions>& IntegratorOptions::Spec() {
  using O = IntegratorOptions;
  static const ParamSpecBinder<O> s = [] {
    ParamSpecBinder<O> b;
    b.Real(&O::rtol, "rtol", "1", "relative error tolerance per step").Above(0).Below(1);
    b.Real(&O::atol, "atol", "1", "absolute error tolerance per step").Above(0);
    b.Real(&O::initial_step, "initial_step", "s", "first trial step").Above(0);
    b.Real(&O::max_step, "max_step", "s", "largest step (0 = unlimited)").AtLeast(0);
    b.Real(&O::event_time_tol, "event_time_tol", "s",
           "width of the bracket that locates a guard crossing")
        .Above(0);
    b.Count(&O::event_max_iter, "event_max_iter", "toms748 iterations per crossing")
        .AtLeast(1)
        .AtMost(10000);
    b.Count(&O::max_steps, "max_steps", "accepted steps per simulation").AtLeast(1).AtMost(1e9);
    b.Count(&O::max_events, "max_events", "guard events per simulation").AtLeast(1).AtMost(1e9);
    b.Real(&O::t_max, "t_max", "s", "simulated time cap per simulation").Above(0);
    b.Real(&O::wall_time_max, "wall_time_max", "s",
           "wall-clock cap per grid point (inf = none): a point still running then ends as "
           "wall_time_limit; not part of the job's identity")
        .Above(0)
        .AtMost(std::numeric_limits<double>::infinity());
    return b;
  }();
  return s;
}

const ParamTable& IntegratorOptions::Table() {
  static const ParamTable t = Spec().Table();
  return t;
}

IntegratorOptions IntegratorOptions::FromParams(const ParamSet& p) { return Spec().Make(p, ""); }

}  // namespace hopstab::hybrid
