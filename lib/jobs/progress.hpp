// Progress of a running sweep on stderr: a line every few seconds (lines mode: for logs,
// e.g. SLURM's, where stderr is a file) or one line redrawn in place (bar mode: a terminal).
#pragma once

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <string>

namespace hopstab::jobs {

enum class ProgressMode { kNone, kBar, kLines };

// What one progress line reports.
struct ProgressFigures {
  std::string job_name;
  std::uint64_t total = 0;     // points this run (or shard) owns
  std::uint64_t done = 0;      // of them finished (earlier runs included)
  std::uint64_t failed = 0;    // of the done ones, failures (earlier runs included)
  std::uint64_t computed = 0;  // finished by this run
  std::uint64_t todo = 0;      // points this run set out to compute
  double elapsed = 0;          // since this run's sweep started [s]
};

// "JOB: 120/6000 points (2.0 %), 3 failed, 4.1 points/s, elapsed 29.0 s, ETA 23 min 54 s":
// the rate is this run's (computed / elapsed), the ETA the points left at that rate ("?"
// before the first point).
std::string ProgressLine(const ProgressFigures& f);

// Seconds between two lines in lines mode after `elapsed` seconds: 2 s at first, a tenth of
// the elapsed time later, at most 60 s (a 10-hour run logs about 700 lines, not 18,000).
double LineInterval(double elapsed);

// The width of the terminal on `fd` (0 if it is not one or does not say).
int TerminalColumns(int fd);

class ProgressReporter {
 public:
  // `columns`: the terminal's width in bar mode (a longer line would wrap, and the carriage
  // return would then redraw only its last row); 0 = no limit.
  ProgressReporter(ProgressMode mode, std::ostream& err, int columns = 0)
      : mode_(mode), err_(err), columns_(columns) {}
  // Called periodically (the sweep's tick, every 0.2 s): prints when due.
  void Update(const ProgressFigures& f);
  // After the sweep: ends the bar's line (the summary follows on stdout).
  void Finish();

 private:
  ProgressMode mode_;
  std::ostream& err_;
  int columns_;
  double next_line_ = -1;  // lines mode: elapsed time of the next line (-1: not started)
  bool drawn_ = false;     // bar mode: a bar is on the screen
};

}  // namespace hopstab::jobs
