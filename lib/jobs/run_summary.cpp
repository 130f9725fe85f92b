#include "jobs/run_summary.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "common/status.hpp"

namespace hopstab::jobs {

std::string FormatDuration(double s) {
  std::ostringstream o;
  if (!std::isfinite(s)) return "?";
  if (s < 60) {
    o << std::fixed << std::setprecision(s < 10 ? 1 : 0) << s << " s";
  } else if (s < 3600) {
    o << int(s / 60) << " min " << std::setw(2) << std::setfill('0') << int(std::fmod(s, 60))
      << " s";
  } else {
    o << int(s / 3600) << " h " << std::setw(2) << std::setfill('0') << int(std::fmod(s, 3600) / 60)
      << " min";
  }
  return o.str();
}

StatusTotals Totals(const std::map<int, std::uint64_t>& counts) {
  StatusTotals t;
  std::ostringstream reasons;
  for (const auto& [code, n] : counts) {
    const Outcome o = Outcome(code);
    if (o == Outcome::kOk)
      t.ok += n;
    else if (o == Outcome::kPending)
      t.pending += n;
    else if (o == Outcome::kNotInShard)
      continue;
    else {
      t.failed += n;
      reasons << (reasons.tellp() > 0 ? ", " : "") << OutcomeName(o) << " " << n;
    }
  }
  t.reasons = reasons.str();
  return t;
}

std::string SummaryLine(const RunFigures& f) {
  const StatusTotals t = Totals(f.counts);
  // The scheduler's throughput: points over the sweep itself (journal appends included).
  const double rate = double(f.computed) / std::max(1e-9, f.sweep_seconds);
  std::ostringstream s;
  s << f.job_name << ": " << t.ok + t.failed << "/" << f.owned << " points done (" << t.ok
    << " ok, " << t.failed << " failed" << (t.reasons.empty() ? "" : ": " + t.reasons) << "); "
    << f.computed << " computed now in " << FormatDuration(f.elapsed) << " ("
    << std::setprecision(4) << rate << " points/s over the sweep, " << f.threads << " thread"
    << (f.threads > 1 ? "s" : "") << "; set-up " << std::setprecision(2) << f.setup_seconds
    << " s, final write " << f.final_write_seconds << " s)";
  if (f.replayed) s << ", " << f.replayed << " recovered from the journal";
  if (f.snapshots) s << ", " << f.snapshots << " interval snapshot" << (f.snapshots > 1 ? "s" : "");
  s << " -> " << f.output;
  return s.str();
}

}  // namespace hopstab::jobs
