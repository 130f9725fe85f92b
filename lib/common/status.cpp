#include "common/status.hpp"

namespace hopstab {
namespace {
struct Entry {
  Outcome code;
  const char* name;
  const char* description;
};
// One row per code; this table is the reason table written to every result file.
constexpr Entry kTable[] = {
    {Outcome::kOk, "ok", "computed"},
    {Outcome::kPending, "pending", "not computed yet"},
    {Outcome::kNotInShard, "not_in_shard", "computed by another shard"},
    {Outcome::kFell, "fell", "the body hit the ground"},
    {Outcome::kWentBackwards, "went_backwards", "forward velocity became negative"},
    {Outcome::kBottomedOut, "bottomed_out", "the leg reached its minimum length"},
    {Outcome::kStepLimit, "step_limit", "integrator step or event cap reached"},
    {Outcome::kNonFinite, "non_finite", "a state or guard value became NaN or infinite"},
    {Outcome::kNoTouchdown, "no_touchdown", "apex too low for the leg to touch down"},
    {Outcome::kNoApex, "no_apex", "take-off with non-positive vertical velocity"},
    {Outcome::kNoConvergence, "no_convergence", "Newton or bisection did not converge"},
    {Outcome::kSingular, "singular", "a linear system was singular"},
    {Outcome::kTimeLimit, "time_limit", "simulated time exceeded the cap"},
    {Outcome::kActuatorLimit, "actuator_limit", "an actuator limit made the motion infeasible"},
    {Outcome::kNotControllable, "not_controllable", "the linearised map is not controllable"},
    {Outcome::kOptimizerFailed, "optimizer_failed", "the optimiser reported failure"},
    {Outcome::kInvalidPoint, "invalid_point", "parameters outside the model's valid range"},
    {Outcome::kApexTooLow, "apex_too_low", "apex lower than the leg needs to swing"},
    {Outcome::kSectionReached, "section_reached", "the Poincare section was reached"},
    {Outcome::kCancelled, "cancelled", "stopped by a signal before it finished (never stored)"},
    {Outcome::kWallTimeLimit, "wall_time_limit",
     "the point ran longer than integrator.wall_time_max (wall clock)"},
    {Outcome::kInternalError, "internal_error", "an exception escaped the analysis"},
};
const Entry* Find(Outcome o) {
  for (const Entry& e : kTable)
    if (e.code == o) return &e;
  return nullptr;
}
}  // namespace

const char* OutcomeName(Outcome o) {
  const Entry* e = Find(o);
  return e ? e->name : "unknown";
}
const char* OutcomeDescription(Outcome o) {
  const Entry* e = Find(o);
  return e ? e->description : "unknown code";
}
const std::vector<Outcome>& AllOutcomes() {
  static const std::vector<Outcome> all = [] {
    std::vector<Outcome> v;
    for (const Entry& e : kTable) v.push_back(e.code);
    return v;
  }();
  return all;
}

}  // namespace hopstab
