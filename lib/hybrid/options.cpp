#include "hybrid/options.hpp"

#include <limits>

namespace hopstab::hybrid {

const ParamTable& IntegratorOptions::Table() {
  static const IntegratorOptions d;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  static const ParamTable t = {
      {"rtol", "1", d.rtol, 0, 1, false, false, "relative error tolerance per step"},
      {"atol", "1", d.atol, 0, kInf, false, false, "absolute error tolerance per step"},
      {"initial_step", "s", d.initial_step, 0, kInf, false, false, "first trial step"},
      {"max_step", "s", d.max_step, 0, kInf, true, false, "largest step (0 = unlimited)"},
      {"event_time_tol", "s", d.event_time_tol, 0, kInf, false, false,
       "width of the bracket that locates a guard crossing"},
      {"event_max_iter", "1", double(d.event_max_iter), 1, 10000, true, true,
       "toms748 iterations per crossing", {}, true},
      {"max_steps", "1", double(d.max_steps), 1, 1e9, true, true,
       "accepted steps per simulation", {}, true},
      {"max_events", "1", double(d.max_events), 1, 1e9, true, true,
       "guard events per simulation", {}, true},
      {"t_max", "s", d.t_max, 0, kInf, false, false, "simulated time cap per simulation"},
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
  return o;
}

}  // namespace hopstab::hybrid
