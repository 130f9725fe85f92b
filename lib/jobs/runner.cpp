#include "jobs/runner.hpp"

#include <tbb/version.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

#include "common/cancel.hpp"
#include "common/errors.hpp"
#include "common/version.hpp"
#include "io/side_files.hpp"
#include "jobs/dry_run.hpp"
#include "jobs/point_eval.hpp"
#include "jobs/run_summary.hpp"
#include "jobs/store.hpp"
#include "jobs/sweep.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::jobs {
using Clock = std::chrono::steady_clock;

namespace {

// What a second signal prints before the process ends (set before each sweep; read by the
// handler, so a plain buffer).
char g_second_signal_note[4096] = "\nhopstab: second signal: exiting now\n";

// Signals taken so far. Two signals pending while the process was stopped are delivered
// together on SIGCONT, possibly to two threads at once: both handlers then saw no stop
// requested yet, and the second signal could be taken for a first. fetch_add on a lock-free
// atomic is async-signal-safe.
std::atomic<int> g_stop_signals{0};
static_assert(std::atomic<int>::is_always_lock_free, "the stop handler must be signal-safe");

extern "C" void OnStopSignal(int sig) {
  if (g_stop_signals.fetch_add(1) > 0 || cancel::StopRequested()) {
    // The second signal: leave now. Only async-signal-safe calls; the journal holds every
    // point handed to the store (a torn last record is cut on the next open).
    const ssize_t w = write(STDERR_FILENO, g_second_signal_note, strlen(g_second_signal_note));
    (void)w;
    _exit(sig == SIGINT ? kExitInterrupted : kExitTerminated);
  }
  cancel::RequestStop(sig);
}

int StopExitCode(int sig) { return sig == SIGINT ? kExitInterrupted : kExitTerminated; }

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string UtcNow() {  // gmtime_r: the store's thread writes snapshots concurrently
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::string Hostname() {
  char b[256] = {0};
  gethostname(b, sizeof b - 1);
  return b;
}

}  // namespace

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

std::uint64_t SchedulingChunk(const JobSpec& job, const analyses::Analysis& analysis,
                              std::uint64_t todo, int threads) {
  if (job.chunk_given) return job.chunk;  // as written
  // At least 8 chunks per thread: oneTBB deals out whole chunks, so a job of fewer points
  // than one chunk (the paper figures' few expensive points) ran on a single thread.
  const std::uint64_t fair =
      std::max<std::uint64_t>(1, todo / (8 * std::uint64_t(std::max(1, threads))));
  std::uint64_t chunk = std::min(job.chunk, fair);
  // Chunks of whole lines where the analysis reuses its look-ahead to the next line.
  if (const std::uint64_t lines = analysis.PreferredChunkLines();
      lines && job.grid.mode == GridMode::kCartesian && !job.grid.axes.empty())
    chunk = std::max(chunk, std::min(lines * job.grid.axes.back().Count(), fair));
  return chunk;
}

std::string OutputPath(const JobSpec& job, const RunOptions& opt) {
  if (!opt.output.empty()) return opt.output;
  if (opt.shard_count == 0) return job.output;
  std::string base = job.output;
  if (base.size() > 3 && base.substr(base.size() - 3) == ".h5") base.resize(base.size() - 3);
  return base + ".shard" + std::to_string(opt.shard_index) + "-of-" +
         std::to_string(opt.shard_count) + ".h5";
}

int RunJob(const JobSpec& job, const RunOptions& opt, std::ostream& out, std::ostream& err) {
  const auto t_start = Clock::now();
  const std::string output = io::RealOutputPath(OutputPath(job, opt));  // a symlink's target
  const OutputPaths paths(output);
  const int threads =
      opt.threads > 0 ? opt.threads : int(std::max(1u, std::thread::hardware_concurrency()));

  const io::ResultLayout layout = LayoutFor(job, opt.shard_index, opt.shard_count);
  // The points this run owns: every point, or shard I of N's round-robin share.
  const PointList owned =
      PointList::Strided(opt.shard_count ? opt.shard_index - 1 : 0,
                         opt.shard_count ? opt.shard_count : 1, layout.points());
  const std::unique_ptr<analyses::Analysis> analysis =
      job.analysis->make(job.analysis_params, *MakeModel(job, job.model_params), job.file);

  if (opt.dry_run) {
    DryRunPlan plan{output, owned, threads, opt.shard_index, opt.shard_count, opt.dry_run_budget};
    plan.restart = opt.restart;
    plan.retry_failed = opt.retry_failed;
    return DryRun(job, *analysis, layout, plan, out, err);
  }

  // A signal that came before the sweep started: stop without writing anything.
  if (const int sig = cancel::StopSignal()) return StopExitCode(sig);

  ResultStore store;
  auto provenance = [&](const std::string& state) {
    const io::Provenance& prev = store.previous();
    auto text = [&](const char* k, const std::string& d) {
      auto it = prev.text.find(k);
      return it == prev.text.end() ? d : it->second;
    };
    auto number = [&](const char* k) {
      auto it = prev.numbers.find(k);
      return it == prev.numbers.end() ? 0.0 : it->second;
    };
    io::Provenance p;
    const std::string now = UtcNow();
    p.text["created_utc"] = text("created_utc", now);
    p.text["updated_utc"] = now;
    p.text["state"] = state;
    p.text["hopstab_version"] = Version();
    p.text["git_revision"] = GitRevision();
    p.text["libraries"] =
        LibraryVersions() + ", oneTBB " + TBB_VERSION_STRING + ", " + io::Hdf5Version();
    p.text["host"] = Hostname();
    p.text["command"] = opt.command_line;
    p.numbers["threads"] = threads;
    p.numbers["wall_seconds"] = number("wall_seconds") + Seconds(t_start, Clock::now());
    p.numbers["runs"] = number("runs") + 1;
    // A run-time knob, not part of the identity (docs/CONTRACTS.md "Stopping").
    if (std::isfinite(job.integrator.wall_time_max))
      p.numbers["wall_time_max"] = job.integrator.wall_time_max;
    return p;
  };
  StoreOptions so;
  so.restart = opt.restart;
  so.retry_failed = opt.retry_failed;
  so.journal_sync_seconds = job.journal_sync_seconds;
  so.snapshot_seconds = job.snapshot_seconds;
  so.job_file = job.file;
  store.Open(output, layout, so, provenance);

  // What is left to do.
  auto needs_work = [&](std::uint64_t i) {
    const Outcome s = Outcome(store.status()[i]);
    return s == Outcome::kPending || (opt.retry_failed && IsFailure(s));
  };
  bool all_owned = true;
  for (std::uint64_t k = 0; k < owned.size() && all_owned; ++k) all_owned = needs_work(owned[k]);
  // A fresh run computes every owned point and needs no index list (memory stays the result
  // arrays alone); a resume lists what is left.
  PointList todo = owned;
  if (!all_owned) {
    std::vector<std::uint64_t> left;
    for (std::uint64_t k = 0; k < owned.size(); ++k)
      if (needs_work(owned[k])) left.push_back(owned[k]);
    todo = PointList::Listed(std::move(left));
  }
  const std::uint64_t already = owned.size() - todo.size();

  std::atomic<std::uint64_t> done_count{0};
  auto write_progress = [&](const std::string& state, double rate) {
    std::string tmp;  // a name of our own, never a planted symlink (io/side_files.hpp)
    try {
      tmp = io::CreateUniqueTemp(paths.progress + ".tmp");
    } catch (const RuntimeFailure&) {
      return;  // the progress file is advisory
    }
    std::ofstream f(tmp, std::ios::trunc);
    f << "state = " << state << "\npid = " << getpid() << "\nupdated_utc = " << UtcNow()
      << "\ntotal = " << owned.size() << "\ndone = " << already + done_count.load()
      << "\nrate_points_per_second = " << rate << "\nthreads = " << threads << "\n";
    f.close();
    if (!f || std::rename(tmp.c_str(), paths.progress.c_str()) != 0) std::remove(tmp.c_str());
  };

  const auto t_sweep = Clock::now();  // set-up (load, first snapshot, journal) ends here
  std::uint64_t failed_before = 0;
  for (std::uint64_t k = 0; k < owned.size(); ++k)
    if (IsFailure(Outcome(store.status()[owned[k]])) && !needs_work(owned[k])) ++failed_before;
  std::atomic<std::uint64_t> failed_now{0};
  ProgressReporter progress(
      opt.quiet ? ProgressMode::kNone : opt.progress, err,
      opt.progress == ProgressMode::kBar ? TerminalColumns(STDERR_FILENO) : 0);
  auto last_progress = t_sweep;
  SweepOptions sw;
  sw.threads = threads;
  sw.chunk = SchedulingChunk(job, *analysis, todo.size(), threads);
  // Tests: hand-overs of this many points, so that the kill test's short runs store many
  // batches each, as long runs do (tests/cli/test_resume.py).
  if (const char* h = std::getenv("HOPSTAB_TEST_HANDOVER_POINTS"))
    sw.handover_points = std::max<std::uint64_t>(1, std::strtoull(h, nullptr, 10));
  SweepCallbacks cb;
  cb.make_evaluator = [&] { return MakeJobEvaluator(job, *analysis, layout, err); };
  // Tests kill the run with SIGKILL once this many points are stored (a kill at a known
  // moment of a sweep that lasts milliseconds; tests/cli/test_determinism.py).
  const char* kill_env = std::getenv("HOPSTAB_TEST_KILL_AFTER_POINTS");
  const std::uint64_t kill_after = kill_env ? std::strtoull(kill_env, nullptr, 10) : 0;
  cb.on_finished = [&](FinishedPoints& p) {
    const size_t n = p.size();
    std::uint64_t nf = 0;
    for (std::int32_t st : p.status) nf += IsFailure(Outcome(st));
    if (!store.Commit(p)) return;
    failed_now.fetch_add(nf);
    if (done_count.fetch_add(n) + n >= kill_after && kill_after) raise(SIGKILL);
  };
  cb.stop = [&] { return store.failed() || cancel::StopRequested(); };
  cb.on_tick = [&] {
    const auto now = Clock::now();
    const double d = double(done_count.load());
    const double rate = d / std::max(1e-9, Seconds(t_start, now));
    if (Seconds(last_progress, now) >= job.journal_sync_seconds) {
      write_progress("running", rate);
      last_progress = now;
    }
    ProgressFigures pf;
    pf.job_name = job.name;
    pf.total = owned.size();
    pf.computed = done_count.load();
    pf.done = already + pf.computed;
    pf.failed = failed_before + failed_now.load();
    pf.todo = todo.size();
    pf.elapsed = Seconds(t_sweep, now);
    progress.Update(pf);
  };
  std::snprintf(g_second_signal_note, sizeof g_second_signal_note,
                "\nhopstab: second signal: exiting now; the points already journalled are kept "
                "(%s). Resume with: %s\n",
                paths.journal.c_str(), opt.resume_command.c_str());
  store.Start();
  RunSweep(todo, layout.payload(), sw, cb);
  progress.Finish();

  const int sig = cancel::StopSignal();
  const auto t_swept = Clock::now();
  RunFigures fig;
  fig.computed = done_count.load();
  fig.sweep_seconds = Seconds(t_sweep, t_swept);
  const double rate = double(fig.computed) / std::max(1e-9, fig.sweep_seconds);

  // Final snapshot; on a complete run the journal is then redundant.
  std::string snapshot_error;
  std::uint64_t pending = 0;
  for (std::uint64_t k = 0; k < owned.size(); ++k)
    if (Outcome(store.status()[owned[k]]) == Outcome::kPending) ++pending;
  const std::string state = pending == 0 ? "complete" : (sig ? "stopped" : "error");
  try {
    store.Finish(state, pending == 0);
    write_progress(state, rate);
  } catch (const std::exception& e) {
    snapshot_error = e.what();
  }
  const std::string io_error = store.error();

  fig.job_name = job.name;
  fig.output = output;
  fig.counts = CountStatus(store.status());
  fig.owned = owned.size();
  fig.replayed = store.replayed();
  fig.snapshots = store.interval_snapshots();
  fig.threads = threads;
  fig.elapsed = Seconds(t_start, t_swept);
  fig.setup_seconds = Seconds(t_start, t_sweep);
  fig.final_write_seconds = Seconds(t_swept, Clock::now());
  out << SummaryLine(fig) << "\n";

  if (!io_error.empty() || !snapshot_error.empty()) {
    err << "hopstab: error: " << (io_error.empty() ? snapshot_error : io_error) << "\n"
        << "hopstab: finished points are preserved in " << output << " and " << paths.journal
        << "; resume with: " << opt.resume_command << "\n";
    return kExitRuntime;
  }
  if (sig) {
    err << "hopstab: stopped by " << (sig == SIGINT ? "SIGINT" : "SIGTERM") << "; "
        << Totals(fig.counts).pending << " points pending. Resume with: " << opt.resume_command
        << "\n";
    return StopExitCode(sig);
  }
  return kExitOk;
}

}  // namespace hopstab::jobs
