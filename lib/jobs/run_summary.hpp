// The lines a run prints: the summary after a sweep and the duration format they share.
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace hopstab::jobs {

// "4.2 s", "45 s", "3 min 05 s", "2 h 10 min"; "?" if not finite.
std::string FormatDuration(double seconds);

struct RunFigures {
  std::string job_name, output;
  std::map<int, std::uint64_t> counts;  // per outcome code, over the whole grid
  std::uint64_t owned = 0;              // points this run (or shard) owns
  std::uint64_t computed = 0;           // points computed by this run
  std::uint64_t replayed = 0;           // journal records recovered at the start
  std::uint64_t snapshots = 0;          // interval snapshots written during the sweep
  int threads = 1;
  double elapsed = 0;        // start to the end of the sweep [s]
  double sweep_seconds = 0;  // first point to the last one handed to the store [s]
  double setup_seconds = 0, final_write_seconds = 0;
};

// ok / failed / pending counts of `counts` (not_in_shard ignored) and the failure reasons.
struct StatusTotals {
  std::uint64_t ok = 0, failed = 0, pending = 0;
  std::string reasons;  // "went_backwards 12, no_apex 3"
};
StatusTotals Totals(const std::map<int, std::uint64_t>& counts);

// "JOB: 3000/3000 points done (2900 ok, 100 failed: ...); 3000 computed now in 1.2 s
// (2.5e+03 points/s over the sweep, 2 threads; set-up 0.02 s, final write 0.01 s) -> OUT"
std::string SummaryLine(const RunFigures& f);

}  // namespace hopstab::jobs
