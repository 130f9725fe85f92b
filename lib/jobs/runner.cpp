#include "jobs/runner.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>
#include <tbb/version.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <mutex>
#include <shared_mutex>
#include <sstream>
#include <thread>

#include "common/errors.hpp"
#include "common/version.hpp"
#include "io/journal.hpp"
#include "io/lock.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::jobs {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::atomic<int> g_stop_signal{0};

extern "C" void OnStopSignal(int sig) { g_stop_signal.store(sig); }

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string UtcNow() {
  std::time_t t = std::time(nullptr);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return b;
}

std::string Hostname() {
  char b[256] = {0};
  gethostname(b, sizeof b - 1);
  return b;
}

std::string FormatDuration(double s) {
  std::ostringstream o;
  if (!std::isfinite(s)) return "?";
  if (s < 60) {
    o << std::fixed << std::setprecision(s < 10 ? 1 : 0) << s << " s";
  } else if (s < 3600) {
    o << int(s / 60) << " min " << int(std::fmod(s, 60)) << " s";
  } else {
    o << int(s / 3600) << " h " << int(std::fmod(s, 3600) / 60) << " min";
  }
  return o.str();
}

// Grid indices a run visits, in order: first, first + stride, ... (every point, or a shard's
// round-robin share) without storing them, or an explicit list (what a resume has left).
class PointList {
 public:
  static PointList Strided(std::uint64_t first, std::uint64_t stride, std::uint64_t npoints) {
    PointList p;
    p.first_ = first;
    p.stride_ = stride;
    p.count_ = npoints > first ? (npoints - first + stride - 1) / stride : 0;
    return p;
  }
  static PointList Listed(std::vector<std::uint64_t> list) {
    PointList p;
    p.count_ = list.size();
    p.list_ = std::move(list);
    return p;
  }
  std::uint64_t size() const { return count_; }
  std::uint64_t operator[](std::uint64_t k) const {
    return list_.empty() ? first_ + k * stride_ : list_[k];
  }

 private:
  std::uint64_t first_ = 0, stride_ = 1, count_ = 0;
  std::vector<std::uint64_t> list_;
};

// Computes one point into `payload` (pre-filled with NaN); the worker's own model cache.
struct Worker {
  ParamSet model_params, analysis_params;
  std::vector<double> model_key;  // model-axis values of the cached model
  std::vector<double> key;        // model-axis values of the current point
  std::unique_ptr<models::Model> model;
  std::vector<double> payload;
  std::vector<char> records;  // encoded journal records not yet appended
  std::vector<std::uint64_t> indices;
  std::vector<std::int32_t> statuses;
  std::vector<double> payloads;
  Clock::time_point buffer_start;
};

std::string Summary(const std::map<int, std::uint64_t>& counts, std::uint64_t* ok,
                    std::uint64_t* failed, std::uint64_t* pending) {
  *ok = *failed = *pending = 0;
  std::ostringstream reasons;
  for (const auto& [code, n] : counts) {
    const Outcome o = Outcome(code);
    if (o == Outcome::kOk)
      *ok += n;
    else if (o == Outcome::kPending)
      *pending += n;
    else if (o == Outcome::kNotInShard)
      continue;
    else {
      *failed += n;
      reasons << (reasons.tellp() > 0 ? ", " : "") << OutcomeName(o) << " " << n;
    }
  }
  return reasons.str();
}

}  // namespace

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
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
  const std::string output = OutputPath(job, opt);
  const OutputPaths paths(output);
  const int threads =
      opt.threads > 0 ? opt.threads : int(std::max(1u, std::thread::hardware_concurrency()));

  io::ResultLayout layout = LayoutFor(job, opt.shard_index, opt.shard_count);
  const std::uint64_t npoints = layout.points();
  const std::uint64_t payload = layout.payload();

  // The points this run owns: every point, or shard I of N's round-robin share.
  const PointList owned = PointList::Strided(opt.shard_count ? opt.shard_index - 1 : 0,
                                             opt.shard_count ? opt.shard_count : 1, npoints);

  std::unique_ptr<analyses::Analysis> analysis =
      job.analysis->make(job.analysis_params, *MakeModel(job, job.model_params), job.file);

  // Per-point evaluation, shared by the dry run and the sweep.
  auto evaluate = [&](Worker& w, std::uint64_t index) -> Outcome {
    std::vector<double>& key = w.key;  // reused: no allocation per point
    key.clear();
    for (size_t a = 0; a < job.grid.axes.size(); ++a) {
      const Axis& ax = job.grid.axes[a];
      const double v = job.grid.Value(index, a);
      if (ax.section == "model") {
        w.model_params.Set(ax.name, v);
        key.push_back(v);
      } else {
        w.analysis_params.Set(ax.name, v);
      }
    }
    std::fill(w.payload.begin(), w.payload.end(), std::numeric_limits<double>::quiet_NaN());
    try {
      if (!w.model || key != w.model_key) {
        w.model.reset();
        w.model = MakeModel(job, w.model_params);
        w.model_key = key;
      }
      analyses::PointContext ctx{*w.model,          w.analysis_params, index,
                                   job.seed,          &w.model_params,   &job.integrator};
      return analysis->Run(ctx, w.payload.data()).code;
    } catch (const ConfigError&) {
      w.model.reset();
      return Outcome::kInvalidPoint;
    } catch (const std::exception& e) {
      static std::once_flag once;
      std::call_once(once, [&] {
        err << "hopstab: point " << index << ": internal error: " << e.what() << "\n";
      });
      return Outcome::kInternalError;
    }
  };
  auto new_worker = [&] {
    Worker w;
    w.model_params = job.model_params;
    w.analysis_params = job.analysis_params;
    w.payload.assign(payload, 0.0);
    return w;
  };

  if (opt.dry_run) {
    // Time a few points spread over the grid; nothing is written.
    Worker w = new_worker();
    const size_t samples = std::min<size_t>(owned.size(), 12);
    const auto t0 = Clock::now();
    for (size_t k = 0; k < samples; ++k) evaluate(w, owned[k * owned.size() / samples]);
    const double per_point = samples ? Seconds(t0, Clock::now()) / double(samples) : 0.0;
    out << job.name << ": " << npoints << " grid points";
    if (opt.shard_count)
      out << " (" << owned.size() << " in shard " << opt.shard_index << "/" << opt.shard_count
          << ")";
    out << ", analysis " << job.analysis->name << ", model " << job.model->name << "\n";
    out << "estimated run time: " << FormatDuration(per_point * double(owned.size()) / threads)
        << " on " << threads << " thread" << (threads > 1 ? "s" : "") << " ("
        << std::setprecision(3) << per_point * 1e3 << " ms per point from " << samples
        << " sampled points)\n";
    out << "output would be: " << output << " (dry run: nothing written)\n";
    return kExitOk;
  }

  // A signal that came before the sweep started: stop without writing anything.
  if (const int sig = g_stop_signal.load())
    return sig == SIGINT ? kExitInterrupted : kExitTerminated;

  // The output's folder must exist (created if we can) and really be writable (access()
  // says yes to root on read-only or virtual file systems): an output conflict, exit 4.
  const fs::path dir = fs::absolute(output).parent_path();
  std::error_code ec;
  fs::create_directories(dir, ec);
  const std::string probe = (dir / (".hopstab-write-test." + std::to_string(getpid()))).string();
  bool writable = false;
  if (std::FILE* pf = fs::is_directory(dir) ? std::fopen(probe.c_str(), "w") : nullptr) {
    const bool put = std::fputc('x', pf) != EOF;
    writable = (std::fclose(pf) == 0) && put;
    std::remove(probe.c_str());
  }
  if (!writable)
    throw OutputConflict(job.file + ": job.output: output directory " + dir.string() +
                         " is not writable (choose another --output or [job] output)");

  io::OutputLock lock;
  try {
    lock.Acquire(output);
  } catch (const RuntimeFailure& e) {
    throw OutputConflict(job.file + ": job.output: cannot lock " + output + " (" + e.what() + ")");
  }

  // Load what a previous run of this job left: snapshot, then the journal on top.
  io::ResultData data = EmptyData(layout);
  io::Provenance prev;
  if (fs::exists(paths.h5)) {
    if (!io::IsHdf5File(paths.h5))
      throw OutputConflict(output + " exists and is not an HDF5 file; refusing to overwrite it");
    io::ResultLayout old;
    io::ResultData old_data;
    try {
      io::ReadResultFile(paths.h5, &old, &old_data, &prev, !opt.restart);
    } catch (const RuntimeFailure& e) {
      throw OutputConflict(output + " exists but cannot be read as a hopstab result (" + e.what() +
                           "); refusing to overwrite it");
    }
    if (old.job_hash != layout.job_hash) {
      std::ostringstream m;
      m << output << " holds a different job (hash " << old.job_hash << ", this job "
        << layout.job_hash << "); nothing written. Differences (- file, + this job):";
      for (const std::string& d : DiffCanonical(old.canonical, layout.canonical)) m << "\n  " << d;
      throw OutputConflict(m.str());
    }
    if (old.shard_index != layout.shard_index || old.shard_count != layout.shard_count)
      throw OutputConflict(output + " holds shard " + std::to_string(old.shard_index) + "/" +
                           std::to_string(old.shard_count) + " of this job, not " +
                           std::to_string(layout.shard_index) + "/" +
                           std::to_string(layout.shard_count));
    if (!opt.restart) data = std::move(old_data);
  }
  io::JournalHeader jh{layout.job_hash, std::uint32_t(payload), npoints};
  if (opt.restart) {
    fs::remove(paths.journal, ec);
    prev = {};
  }

  const std::string created = prev.text.count("created_utc") ? prev.text["created_utc"] : UtcNow();
  const double prior_wall = prev.numbers.count("wall_seconds") ? prev.numbers["wall_seconds"] : 0.0;
  const double prior_runs = prev.numbers.count("runs") ? prev.numbers["runs"] : 0.0;
  auto provenance = [&](const std::string& state) {
    io::Provenance p;
    p.text["created_utc"] = created;
    p.text["updated_utc"] = UtcNow();
    p.text["state"] = state;
    p.text["hopstab_version"] = Version();
    p.text["git_revision"] = GitRevision();
    p.text["libraries"] =
        LibraryVersions() + ", oneTBB " + TBB_VERSION_STRING + ", " + io::Hdf5Version();
    p.text["host"] = Hostname();
    p.text["command"] = opt.command_line;
    p.numbers["threads"] = threads;
    p.numbers["wall_seconds"] = prior_wall + Seconds(t_start, Clock::now());
    p.numbers["runs"] = prior_runs + 1;
    return p;
  };

  // Snapshot first (a journal never exists without a snapshot beside it), then the journal.
  if (!fs::exists(paths.h5) || opt.restart)
    io::WriteResultFile(paths.h5, layout, data, provenance("running"));
  io::Journal journal;
  std::uint64_t replayed = 0;
  journal.Open(paths.journal, jh, [&](const io::JournalRecord& r) {
    ApplyRecord(layout, r.index, r.status, r.payload, &data);
    ++replayed;
  });

  // What is left to do.
  auto needs_work = [&](std::uint64_t i) {
    const Outcome s = Outcome(data.status[i]);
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

  // Shared state of the sweep. Workers scatter their finished points into the arrays under a
  // shared lock of `data_mu` (each point belongs to one worker, so scatters never overlap),
  // then append their journal records under `journal_mu`; a snapshot holds `journal_mu` and
  // `data_mu` exclusively. Scatter before append: a snapshot may then hold points whose records
  // come after its journal truncation (replaying them again is harmless), but never miss a
  // journalled point. Lock order journal_mu -> data_mu; a worker never holds both.
  std::shared_mutex data_mu;
  std::mutex journal_mu;
  std::atomic<std::uint64_t> done_count{0};
  std::string io_error;  // under journal_mu
  std::atomic<bool> stop{false};
  auto last_sync = Clock::now(), last_snapshot = Clock::now();  // under journal_mu

  auto write_progress = [&](const std::string& state, double rate) {
    std::ofstream f(paths.progress + ".tmp", std::ios::trunc);
    f << "state = " << state << "\npid = " << getpid() << "\nupdated_utc = " << UtcNow()
      << "\ntotal = " << owned.size() << "\ndone = " << already + done_count.load()
      << "\nrate_points_per_second = " << rate << "\nthreads = " << threads << "\n";
    f.close();
    if (f) std::rename((paths.progress + ".tmp").c_str(), paths.progress.c_str());
  };

  // A worker's buffered points: into the in-memory arrays, then into the journal; sync and
  // snapshot when due.
  auto flush = [&](Worker& w) {
    if (w.indices.empty()) return;
    if (!stop.load()) {
      {
        std::shared_lock<std::shared_mutex> g(data_mu);
        for (size_t k = 0; k < w.indices.size(); ++k)
          ApplyRecord(layout, w.indices[k], w.statuses[k], w.payloads.data() + k * payload, &data);
      }
      done_count.fetch_add(w.indices.size());
      std::lock_guard<std::mutex> j(journal_mu);
      if (io_error.empty()) {
        try {
          journal.Append(w.records);
          const auto now = Clock::now();
          if (Seconds(last_sync, now) >= job.journal_sync_seconds) {
            journal.Sync();
            last_sync = now;
            write_progress("running", done_count.load() / std::max(1e-9, Seconds(t_start, now)));
          }
          if (Seconds(last_snapshot, now) >= job.snapshot_seconds) {
            std::unique_lock<std::shared_mutex> d(data_mu);
            io::WriteResultFile(paths.h5, layout, data, provenance("running"));
            journal.Truncate();  // the snapshot now holds every journalled record
            last_snapshot = now;
          }
        } catch (const std::exception& e) {
          io_error = e.what();
          stop.store(true);
        }
      }
    }
    w.records.clear();
    w.indices.clear();
    w.statuses.clear();
    w.payloads.clear();
  };

  tbb::enumerable_thread_specific<Worker> workers(new_worker);
  const auto t_sweep = Clock::now();  // set-up (load, first snapshot, journal) ends here
  std::atomic<bool> finished{false};
  std::mutex done_mu;
  std::condition_variable done_cv;
  std::thread runner([&] {
    tbb::task_arena arena(threads);
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<size_t>(0, todo.size(), size_t(job.chunk)),
          [&](const tbb::blocked_range<size_t>& r) {
            Worker& w = workers.local();
            w.buffer_start = Clock::now();
            for (size_t k = r.begin(); k != r.end(); ++k) {
              if (stop.load(std::memory_order_relaxed) ||
                  g_stop_signal.load(std::memory_order_relaxed))
                break;
              const std::uint64_t index = todo[k];
              const Outcome o = evaluate(w, index);
              journal.Encode(index, std::int32_t(o), w.payload.data(), &w.records);
              w.indices.push_back(index);
              w.statuses.push_back(std::int32_t(o));
              w.payloads.insert(w.payloads.end(), w.payload.begin(), w.payload.end());
              // Expensive points are flushed one by one, so a kill loses little work.
              if (Seconds(w.buffer_start, Clock::now()) > 0.25) {
                flush(w);
                w.buffer_start = Clock::now();
              }
            }
            flush(w);
          },
          tbb::simple_partitioner());
    });
    {
      std::lock_guard<std::mutex> g(done_mu);
      finished.store(true);
    }
    done_cv.notify_all();
  });

  // Progress line while the workers run.
  const bool draw = opt.progress && !opt.quiet;
  while (!finished.load()) {
    {
      std::unique_lock<std::mutex> g(done_mu);
      done_cv.wait_for(g, std::chrono::milliseconds(200), [&] { return finished.load(); });
    }
    if (draw && !finished.load()) {
      const double el = Seconds(t_start, Clock::now());
      const double d = double(done_count.load());
      const double rate = d / std::max(1e-9, el);
      const double eta = rate > 0 ? (double(todo.size()) - d) / rate : NAN;
      out << "\r" << job.name << ": " << already + std::uint64_t(d) << "/" << owned.size()
          << " points  " << std::fixed << std::setprecision(0) << rate << " points/s  ETA "
          << FormatDuration(eta) << "    " << std::flush;
      out.unsetf(std::ios::fixed);
    }
  }
  runner.join();
  if (draw) out << "\n";

  const int sig = g_stop_signal.load();
  const auto t_swept = Clock::now();
  const double elapsed = Seconds(t_start, t_swept);
  // The scheduler's throughput: points over the sweep itself (journal appends included).
  const double sweep_seconds = Seconds(t_sweep, t_swept);
  const std::uint64_t computed = done_count.load();
  const double rate = computed / std::max(1e-9, sweep_seconds);

  // Final snapshot; on a complete run the journal is then redundant.
  std::string snapshot_error;
  try {
    std::uint64_t pending = 0;
    for (std::uint64_t k = 0; k < owned.size(); ++k)
      if (Outcome(data.status[owned[k]]) == Outcome::kPending) ++pending;
    const std::string state = pending == 0 ? "complete" : (sig ? "stopped" : "error");
    // The snapshot is durable (fsync'd, renamed, directory fsync'd) before the journal is
    // dropped, so the journal needs no fsync of its own here.
    io::WriteResultFile(paths.h5, layout, data, provenance(state));
    if (pending == 0) {
      journal.Close();
      fs::remove(paths.journal, ec);
    } else {
      journal.Truncate();
      journal.Close();
    }
    write_progress(state, rate);
  } catch (const std::exception& e) {
    snapshot_error = e.what();
  }

  std::uint64_t ok = 0, failed = 0, pending = 0;
  const std::string reasons = Summary(CountStatus(data), &ok, &failed, &pending);
  std::ostringstream s;
  s << job.name << ": " << ok + failed << "/" << owned.size() << " points done (" << ok << " ok, "
    << failed << " failed" << (reasons.empty() ? "" : ": " + reasons) << "); " << computed
    << " computed now in " << FormatDuration(elapsed) << " (" << std::setprecision(4) << rate
    << " points/s over the sweep, " << threads << " thread" << (threads > 1 ? "s" : "")
    << "; set-up " << std::setprecision(2) << Seconds(t_start, t_sweep) << " s, final write "
    << Seconds(t_swept, Clock::now()) << " s)";
  if (replayed) s << ", " << replayed << " recovered from the journal";
  s << " -> " << output;
  out << s.str() << "\n";

  if (!io_error.empty() || !snapshot_error.empty()) {
    err << "hopstab: error: " << (io_error.empty() ? snapshot_error : io_error) << "\n"
        << "hopstab: finished points are preserved in " << output << " and " << paths.journal
        << "; resume with: " << opt.resume_command << "\n";
    return kExitRuntime;
  }
  if (sig) {
    err << "hopstab: stopped by " << (sig == SIGINT ? "SIGINT" : "SIGTERM") << "; " << pending
        << " points pending. Resume with: " << opt.resume_command << "\n";
    return sig == SIGINT ? kExitInterrupted : kExitTerminated;
  }
  return kExitOk;
}

}  // namespace hopstab::jobs
