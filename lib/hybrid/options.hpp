// Integrator options: every numerical knob of the hybrid engine, with its default and meaning.
// Settable from the job file's [integrator] section; the values used are written into the
// result file (/options/integrator).
#pragma once

#include <limits>

#include "common/param_binder.hpp"
#include "common/params.hpp"

namespace hopstab::hybrid {

struct IntegratorOptions {
  // Dormand-Prince 5(4) error control: per component, err <= atol + rtol * |x|.
  double rtol = 1e-8;
  double atol = 1e-8;
  // First trial step after (re)initialisation at t0 or after an event [s].
  double initial_step = 1e-3;
  // Largest step [s]; 0 = unlimited. A guard that crosses and returns within one step is not
  // seen, so models with fast guards set this.
  double max_step = 0.0;
  // Guard crossings are located by toms748 until the bracket is narrower than this [s].
  double event_time_tol = 1e-13;
  // Bisection iterations of toms748 per crossing.
  int event_max_iter = 100;
  // Caps: accepted steps and guard events per simulation, simulated time [s].
  int max_steps = 100000;
  int max_events = 1000;
  double t_max = 100.0;
  // Wall-clock cap per grid point [s] (inf = none): a point still running after this long
  // ends with outcome wall_time_limit, fields NaN. It is a run-time knob, not part of the
  // job's identity (docs/CONTRACTS.md "Stopping"); read by jobs/point_eval through
  // common/cancel.hpp, not by the engine itself.
  double wall_time_max = std::numeric_limits<double>::infinity();

  // The [integrator] section: each key bound to its member (key, unit, range, doc; the
  // default is the member's initializer), its table, and the options from resolved values.
  static const ParamSpecBinder<IntegratorOptions>& Spec();
  static const ParamTable& Table();
  static IntegratorOptions FromParams(const ParamSet& p);
};

}  // namespace hopstab::hybrid
