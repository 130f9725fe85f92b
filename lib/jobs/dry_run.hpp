// `hopstab run --dry-run`: the grid size and a run-time estimate in bounded time.
//
// A handful of runs of consecutive points still to do (all of them on a fresh output; the
// pending ones of an existing one), each up to a scheduling chunk, are timed one after another
// under a wall-clock budget, each run with an equal share of it; each point runs with the
// budget left as its deadline (common/cancel.hpp), so one expensive point cannot make the dry
// run take longer than the budget. Nothing is written.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include "analyses/analysis.hpp"
#include "io/result_file.hpp"
#include "jobs/job_spec.hpp"
#include "jobs/sweep.hpp"

namespace hopstab::jobs {

struct DryRunPlan {
  std::string output;
  PointList owned;  // the points of this run (or shard)
  int threads = 1;
  std::uint64_t shard_index = 0, shard_count = 0;
  double budget = 3.0;  // seconds spent timing samples, at most (plus one engine poll)
  bool restart = false, retry_failed = false;
};

// Fewer finished sample points than this make the estimate "rough".
inline constexpr int kDryRunSamplesForEstimate = 5;
// At most this many runs of consecutive points are timed.
inline constexpr int kDryRunMaxSamples = 12;

// Prints the estimate to `out`; returns the exit code (4 if the output holds another job).
int DryRun(const JobSpec& job, const analyses::Analysis& analysis, const io::ResultLayout& layout,
           const DryRunPlan& plan, std::ostream& out, std::ostream& err);

}  // namespace hopstab::jobs
