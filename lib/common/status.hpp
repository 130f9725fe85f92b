// Outcome codes of every numerical routine and of every grid point, and their reason strings.
//
// The numeric values are part of the result-file schema (docs/SCHEMA.md): append new codes,
// never renumber. A failed point is data: its code goes into /results/status and the table
// of reasons is written next to it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hopstab {

enum class Outcome : std::int8_t {
  kOk = 0,                // computed; the analysis result is valid
  kPending = -1,          // not computed yet (store only)
  kNotInShard = -2,       // belongs to another shard (shard files only)
  kFell = 1,              // the body hit the ground
  kWentBackwards = 2,     // forward velocity became negative
  kBottomedOut = 3,       // the leg reached its minimum length
  kStepLimit = 4,         // integrator step or event cap reached
  kNonFinite = 5,         // a state or guard value became NaN or infinite
  kNoTouchdown = 6,       // the apex is too low for the leg to touch down
  kNoApex = 7,            // take-off with non-positive vertical velocity: no apex follows
  kNoConvergence = 8,     // Newton or bisection did not converge
  kSingular = 9,          // a linear system was singular
  kTimeLimit = 10,        // simulated time exceeded the cap
  kActuatorLimit = 11,    // an actuator limit made the motion infeasible
  kNotControllable = 12,  // the linearised map is not controllable
  kOptimizerFailed = 13,  // the optimiser reported failure
  kInvalidPoint = 14,     // the parameters of this point are outside the model's valid range
  kApexTooLow = 15,       // apex lower than the leg needs to swing
  kSectionReached = 16,   // engine only: the Poincare section was reached (not a failure)
  kCancelled = 17,        // a stop was requested (signal) while it ran: never stored, the
                          // point stays pending (common/cancel.hpp)
  kWallTimeLimit = 18,    // the point exceeded integrator.wall_time_max of wall-clock time
  kInternalError = 99,    // an exception escaped the analysis (a bug: report it)
};

// Short machine name ("fell") and one-line description, for the result file's reason table.
const char* OutcomeName(Outcome o);
const char* OutcomeDescription(Outcome o);
// Every code, in schema order, for writing the reason table.
const std::vector<Outcome>& AllOutcomes();

// True for the outcomes of points never computed in the file at hand (pending, another
// shard's): their fields hold no values, and a file has NaN there.
inline bool NeverComputed(Outcome o) { return o == Outcome::kPending || o == Outcome::kNotInShard; }

inline bool IsFailure(Outcome o) {
  return o != Outcome::kOk && o != Outcome::kPending && o != Outcome::kNotInShard &&
         o != Outcome::kSectionReached;
}

// The result of a numerical routine (Ceres style): a code, a human message, and the counters
// that say how hard it worked.
struct Status {
  Outcome code = Outcome::kOk;
  std::string message;
  int iterations = 0;
  double residual = 0.0;

  bool ok() const { return code == Outcome::kOk; }
  static Status Ok() { return {}; }
  static Status Fail(Outcome c, std::string msg = {}) { return {c, std::move(msg), 0, 0.0}; }
};

}  // namespace hopstab
