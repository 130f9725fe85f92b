// Running a job: resume from the snapshot + journal, fan the pending points across threads
// (oneTBB), journal each finished chunk, snapshot the HDF5 file, stop cleanly on a signal.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include "analyses/analysis.hpp"
#include "jobs/job_spec.hpp"
#include "jobs/progress.hpp"

namespace hopstab::jobs {

struct RunOptions {
  int threads = 0;            // 0 = all cores
  std::string output;         // overrides [job] output
  bool restart = false;       // discard previous results of the same job
  bool retry_failed = false;  // recompute points whose status is a failure
  bool quiet = false;
  bool dry_run = false;
  ProgressMode progress = ProgressMode::kNone;  // on stderr (the CLI resolves --progress auto)
  double dry_run_budget = 3.0;  // --dry-run: wall-clock seconds spent timing sample points
  std::uint64_t shard_index = 0, shard_count = 0;  // 1-based I of N, or 0/0
  std::string resume_command;                      // printed after an interruption
  std::string command_line;                        // for provenance
};

// Points per scheduling chunk for `todo` points on `threads` threads: [job] chunk as written;
// else the default (64) or the whole lines the analysis prefers (Analysis::PreferredChunkLines),
// but no more than makes 8 chunks per thread.
std::uint64_t SchedulingChunk(const JobSpec& job, const analyses::Analysis& analysis,
                              std::uint64_t todo, int threads);

// Output path for a job and options (default results/<name>.h5, or .shardI-of-N.h5).
std::string OutputPath(const JobSpec& job, const RunOptions& opt);

// Returns the process exit code (errors.hpp); messages go to `out` / `err`.
int RunJob(const JobSpec& job, const RunOptions& opt, std::ostream& out, std::ostream& err);

// Installs SIGINT/SIGTERM handlers: the first signal asks the run to stop (the process-wide
// stop token, common/cancel.hpp: points in progress are cut short and stay pending, the
// journal and a final snapshot are written, exit 130/143); a second one ends the process at
// once with the same exit code (what was journalled is kept, as after SIGKILL).
void InstallStopHandlers();

}  // namespace hopstab::jobs
