#include "jobs/dry_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <ostream>
#include <vector>

#include "common/errors.hpp"
#include "jobs/point_eval.hpp"
#include "jobs/run_summary.hpp"
#include "jobs/runner.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::jobs {
namespace {
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

int DryRun(const JobSpec& job, const analyses::Analysis& analysis, const io::ResultLayout& layout,
           const DryRunPlan& plan, std::ostream& out, std::ostream& err) {
  const auto t0 = Clock::now();
  // What a run would compute: every owned point, or the pending ones of an existing output.
  std::vector<std::uint64_t> todo;
  bool existing = false;
  if (!plan.restart && std::filesystem::exists(plan.output)) {
    io::ResultLayout old;
    io::ResultData data;
    LoadSweep(plan.output, &old, &data, nullptr, nullptr);
    if (old.job_hash != layout.job_hash || old.points() != layout.points()) {
      out << "output " << plan.output << " holds another job (hash " << old.job_hash
          << ", this job " << layout.job_hash << "): a run would refuse it (exit 4)\n";
      return kExitOutputConflict;
    }
    existing = true;
    for (std::uint64_t k = 0; k < plan.owned.size(); ++k) {
      const Outcome s = Outcome(data.status[plan.owned[k]]);
      if (s == Outcome::kPending || (plan.retry_failed && IsFailure(s)))
        todo.push_back(plan.owned[k]);
    }
  }
  // The budget is for sampling: reading a large existing output is the reader's cost (it
  // checks the whole file), the same as `hopstab status` pays.
  const double read_seconds = Since(t0);
  const auto t_sample = Clock::now();
  const std::uint64_t n_todo = existing ? todo.size() : plan.owned.size();
  auto todo_at = [&](std::uint64_t k) { return existing ? todo[k] : plan.owned[k]; };

  // Samples spread over the points to do (golden-ratio order: the first few already span the
  // grid, whatever the budget lets through). Each is a run of consecutive points, up to a
  // scheduling chunk, through one evaluator, as a worker computes them: what a point carries
  // to the next (a model built once per line, warm starts, a look-ahead to the next line)
  // costs what it costs in the sweep. A run ends before a point that would likely overrun its
  // share of the budget (expensive points: one per run, spread over the grid) or at a point an
  // earlier run timed; each point runs with the budget left as its deadline.
  const int max_samples = int(std::min<std::uint64_t>(n_todo, kDryRunMaxSamples));
  // A run is as long as a chunk of a large job: a worker mostly takes a small job's chunks
  // in index order too, carrying its state from one to the next.
  const std::uint64_t run_len = std::min<std::uint64_t>(
      SchedulingChunk(job, analysis, std::uint64_t(1) << 62, 1), std::uint64_t(1) << 16);
  const double share = plan.budget / std::max(1, max_samples);
  double wall_cap = job.integrator.wall_time_max;
  auto eval = MakeJobEvaluator(job, analysis, layout, err, &wall_cap);
  std::vector<double> payload(layout.payload());
  std::map<std::uint64_t, std::uint64_t> timed_runs;  // [first, end) of the runs so far
  auto taken = [&](std::uint64_t k) {
    auto it = timed_runs.upper_bound(k);
    return it != timed_runs.begin() && std::prev(it)->second > k;
  };
  std::uint64_t finished = 0;
  int runs = 0;
  bool cut = false;  // the last point ran out of budget: its time is a lower bound
  double total = 0;
  for (int j = 0; j < max_samples && !cut; ++j) {
    if (plan.budget - Since(t_sample) <= 0) break;
    std::uint64_t k = std::uint64_t(std::fmod(0.5 + j * 0.6180339887498949, 1.0) * double(n_todo));
    k = std::min(k, n_todo - 1);
    for (std::uint64_t tries = 0; taken(k) && tries < n_todo; ++tries) k = (k + 1) % n_todo;
    if (taken(k)) break;  // every point timed
    const std::uint64_t first = k;
    const auto t_run = Clock::now();
    double last = 0;  // the run's last point [s]: the next one is expected to take as long
    for (; k < n_todo && k - first < run_len && !taken(k); ++k) {
      const double left = plan.budget - Since(t_sample);
      if (k > first && (Since(t_run) + last > share || left <= 0)) break;
      // The job's own cap stays in force; the budget cuts a point that would outlast it.
      const bool budget_cuts = left < job.integrator.wall_time_max;
      wall_cap = std::min(job.integrator.wall_time_max, left);
      const auto ts = Clock::now();
      const Outcome o = eval->Evaluate(todo_at(k), payload.data());
      last = Since(ts);
      total += last;
      if (o == Outcome::kCancelled) return kExitInterrupted;  // unreachable: no handlers
      if (o == Outcome::kWallTimeLimit && budget_cuts) {
        cut = true;
        ++k;
        break;
      }
      ++finished;  // a point the job's own cap cuts costs that cap in a real run, too
    }
    timed_runs[first] = k;
    ++runs;
  }
  const std::uint64_t timed = finished + (cut ? 1 : 0);
  const double per_point = timed ? total / double(timed) : 0.0;

  out << job.name << ": " << layout.points() << " grid points";
  if (plan.shard_count)
    out << " (" << plan.owned.size() << " in shard " << plan.shard_index << "/" << plan.shard_count
        << ")";
  out << ", analysis " << job.analysis->name << ", model " << job.model->name() << "\n";
  if (existing)
    out << "to do: " << n_todo << " of " << plan.owned.size() << " points (the rest are in "
        << plan.output << ", read in " << FormatDuration(read_seconds) << ")\n";
  if (n_todo == 0) {
    out << "nothing to compute: a run would leave " << plan.output << " as it is\n";
    out << "output would be: " << plan.output << " (dry run: nothing written)\n";
    return kExitOk;
  }
  if (timed == 0) {  // cannot happen with a positive budget; said plainly if it does
    out << "estimated run time: unknown (no sample point ran within the "
        << FormatDuration(plan.budget) << " budget)\n";
    out << "output would be: " << plan.output << " (dry run: nothing written)\n";
    return kExitOk;
  }
  // Points are dealt to the threads: no faster than one point per thread at a time.
  const double estimate = per_point * std::ceil(double(n_todo) / plan.threads);
  out << "estimated run time: " << (cut ? "at least " : "") << FormatDuration(estimate) << " on "
      << plan.threads << " thread" << (plan.threads > 1 ? "s" : "") << " ("
      << (cut ? "at least " : "") << std::setprecision(3) << per_point * 1e3 << " ms per point, "
      << finished << " of " << n_todo << " points timed in " << runs << " run"
      << (runs == 1 ? "" : "s") << " of consecutive points within the "
      << FormatDuration(plan.budget) << " budget" << (cut ? ", the last one cut at the budget" : "")
      << ")\n";
  if (finished < std::min<std::uint64_t>(kDryRunSamplesForEstimate, n_todo))
    out << "the estimate is rough: " << finished << " sample point" << (finished == 1 ? "" : "s")
        << " finished (" << kDryRunSamplesForEstimate
        << " or more make it firmer); expensive points make the real run longer\n";
  // The first point of a run of a warm-started stability job (analysis.warm_start =
  // neighbour) may solve up to min(warm_block, line length) - 1 points before it to get its
  // neighbour, which the sweep carries along instead (but for the same cost at each chunk
  // start): where runs are short (expensive points), the time per point is too high by up to
  // that many extra solves per run.
  if (job.analysis_params.Has("warm_start") && job.analysis_params.Get("warm_start") == 1.0 &&
      timed > 0) {
    const auto& axes = job.grid.axes;
    const double line = job.grid.mode != GridMode::kCartesian ? double(layout.points())
                        : axes.empty()                        ? 1.0
                                                              : double(axes.back().Count());
    const double extra = double(runs) *
                         (std::min(job.analysis_params.Get("warm_block"), line) - 1.0) /
                         double(timed);
    if (extra > 0.25)
      out << "the estimate is an upper bound, up to " << std::setprecision(2) << 1.0 + extra
          << "x too high: with warm_start = neighbour the first point of each run of samples "
             "also solves the points before it in its warm_block, which a run carries from "
             "point to point\n";
  }
  out << "output would be: " << plan.output << " (dry run: nothing written)\n";
  return kExitOk;
}

}  // namespace hopstab::jobs
