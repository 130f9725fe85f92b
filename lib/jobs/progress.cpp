#include "jobs/progress.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "jobs/run_summary.hpp"

namespace hopstab::jobs {

std::string ProgressLine(const ProgressFigures& f) {
  const double rate = f.elapsed > 0 ? double(f.computed) / f.elapsed : 0.0;
  const double left = double(f.todo > f.computed ? f.todo - f.computed : 0);
  const double eta = rate > 0 ? left / rate : (left == 0 ? 0.0 : NAN);
  std::ostringstream s;
  s << f.job_name << ": " << f.done << "/" << f.total << " points (" << std::fixed
    << std::setprecision(1) << (f.total ? 100.0 * double(f.done) / double(f.total) : 100.0)
    << " %), " << f.failed << " failed, " << std::setprecision(rate < 10 ? 2 : 0) << rate
    << " points/s, elapsed " << FormatDuration(f.elapsed) << ", ETA " << FormatDuration(eta);
  return s.str();
}

int TerminalColumns(int fd) {
  winsize w{};
  if (!isatty(fd) || ioctl(fd, TIOCGWINSZ, &w) != 0) return 0;
  return int(w.ws_col);
}

double LineInterval(double elapsed) { return std::clamp(elapsed / 10.0, 2.0, 60.0); }

void ProgressReporter::Update(const ProgressFigures& f) {
  if (mode_ == ProgressMode::kLines) {
    if (next_line_ < 0) next_line_ = LineInterval(0);
    if (f.elapsed < next_line_) return;
    err_ << ProgressLine(f) << "\n" << std::flush;
    next_line_ = f.elapsed + LineInterval(f.elapsed);
  } else if (mode_ == ProgressMode::kBar) {
    // Carriage return, the line, clear to the end of the line: a shorter line leaves no
    // characters of the longer one before it.
    std::string line = ProgressLine(f);
    if (columns_ > 1 && line.size() >= size_t(columns_)) line.resize(size_t(columns_ - 1));
    err_ << "\r" << line << "\033[K" << std::flush;
    drawn_ = true;
  }
}

void ProgressReporter::Finish() {
  if (drawn_) err_ << "\n" << std::flush;
  drawn_ = false;
}

}  // namespace hopstab::jobs
