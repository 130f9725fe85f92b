#include "hybrid/options.hpp"

#include <limits>

namespace hopstab::hybrid {

const ParamTable& IntegratorOptions::Table() {
  static const IntegratorOptions d;
  static const ParamTable t = {
      ParamSpec::Real("rtol", "1", "relative error tolerance per step")
          .Default(d.rtol)
          .Above(0)
          .Below(1),
      ParamSpec::Real("atol", "1", "absolute error tolerance per step").Default(d.atol).Above(0),
      ParamSpec::Real("initial_step", "s", "first trial step").Default(d.initial_step).Above(0),
      ParamSpec::Real("max_step", "s", "largest step (0 = unlimited)")
          .Default(d.max_step)
          .AtLeast(0),
      ParamSpec::Real("event_time_tol", "s", "width of the bracket that locates a guard crossing")
          .Default(d.event_time_tol)
          .Above(0),
      ParamSpec::Real("event_max_iter", "1", "toms748 iterations per crossing")
          .Default(double(d.event_max_iter))
          .AtLeast(1)
          .AtMost(10000)
          .Integer(),
      ParamSpec::Real("max_steps", "1", "accepted steps per simulation")
          .Default(double(d.max_steps))
          .AtLeast(1)
          .AtMost(1e9)
          .Integer(),
      ParamSpec::Real("max_events", "1", "guard events per simulation")
          .Default(double(d.max_events))
          .AtLeast(1)
          .AtMost(1e9)
          .Integer(),
      ParamSpec::Real("t_max", "s", "simulated time cap per simulation").Default(d.t_max).Above(0),
      ParamSpec::Real("wall_time_max", "s",
                      "wall-clock cap per grid point (inf = none): a point still running then "
                      "ends as wall_time_limit; not part of the job's identity")
          .Default(d.wall_time_max)
          .Above(0)
          .AtMost(std::numeric_limits<double>::infinity()),
  };
  return t;
}

IntegratorOptions IntegratorOptions::FromParams(const ParamSet& p) {
  IntegratorOptions o;
  o.rtol = p.Get("rtol");
  o.atol = p.Get("atol");
  o.initial_step = p.Get("initial_step");
  o.max_step = p.Get("max_step");
  o.event_time_tol = p.Get("event_time_tol");
  o.event_max_iter = int(p.Get("event_max_iter"));
  o.max_steps = int(p.Get("max_steps"));
  o.max_events = int(p.Get("max_events"));
  o.t_max = p.Get("t_max");
  o.wall_time_max = p.Get("wall_time_max");
  return o;
}

}  // namespace hopstab::hybrid
