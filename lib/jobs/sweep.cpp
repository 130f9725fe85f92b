#include "jobs/sweep.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace hopstab::jobs {
namespace {
using Clock = std::chrono::steady_clock;

// The hand-over check runs after every point: a coarse clock (the kernel's tick, a few ms,
// against flush_seconds of 0.25 s) costs a few ns where the precise one cost 1.3 % of a cheap
// SLIP sweep's worker time on this VM (perf: clock_gettime and the vDSO).
double CoarseSeconds() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC_COARSE, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// One worker thread's state. `done` and `buffer_start` are under `mu`: the worker takes it to
// add a point, the calling thread to hand over what a worker busy with a long point holds.
struct Worker {
  std::unique_ptr<PointEvaluator> eval;
  std::vector<double> payload;
  std::mutex mu;
  FinishedPoints done;
  double buffer_start = 0;  // CoarseSeconds()
};
}  // namespace

PointList PointList::Strided(std::uint64_t first, std::uint64_t stride, std::uint64_t npoints) {
  PointList p;
  p.first_ = first;
  p.stride_ = stride;
  p.count_ = npoints > first ? (npoints - first + stride - 1) / stride : 0;
  return p;
}

PointList PointList::Listed(std::vector<std::uint64_t> list) {
  PointList p;
  p.count_ = list.size();
  p.list_ = std::move(list);
  return p;
}

std::uint64_t RunSweep(const PointList& todo, size_t payload_size, const SweepOptions& opt,
                       const SweepCallbacks& cb) {
  std::atomic<std::uint64_t> evaluated{0};
  std::mutex registry_mu;
  std::vector<std::unique_ptr<Worker>> registry;  // every worker, for the calling thread
  tbb::enumerable_thread_specific<Worker*> workers([&] {
    auto w = std::make_unique<Worker>();
    w->eval = cb.make_evaluator();
    w->payload.assign(payload_size, 0.0);
    std::lock_guard<std::mutex> g(registry_mu);
    registry.push_back(std::move(w));
    return registry.back().get();
  });
  auto hand_over = [&](Worker& w) {  // w.mu held
    if (w.done.empty()) return;
    evaluated.fetch_add(w.done.size());
    cb.on_finished(w.done);
    w.done.clear();
  };
  const double flush_after = opt.flush_seconds;
  const std::uint64_t max_points = std::max<std::uint64_t>(1, opt.handover_points);
  const std::uint64_t max_doubles = std::max<std::uint64_t>(1, opt.handover_bytes / sizeof(double));

  std::atomic<bool> finished{false};
  std::mutex done_mu;
  std::condition_variable done_cv;
  std::thread runner([&] {
    tbb::task_arena arena(opt.threads);
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<size_t>(0, todo.size(), size_t(opt.chunk)),
          [&](const tbb::blocked_range<size_t>& r) {
            Worker& w = *workers.local();
            for (size_t k = r.begin(); k != r.end(); ++k) {
              if (cb.stop()) break;
              const std::uint64_t index = todo[k];
              const Outcome o = w.eval->Evaluate(index, w.payload.data());
              if (o == Outcome::kCancelled) break;  // not a result: the point stays pending
              std::lock_guard<std::mutex> g(w.mu);
              if (w.done.empty()) w.buffer_start = CoarseSeconds();
              w.done.index.push_back(index);
              w.done.status.push_back(std::int32_t(o));
              w.done.payload.insert(w.done.payload.end(), w.payload.begin(), w.payload.end());
              // Expensive points are handed over one by one, so a kill loses little work.
              if (w.done.size() >= max_points || w.done.payload.size() >= max_doubles ||
                  CoarseSeconds() - w.buffer_start > flush_after)
                hand_over(w);
            }
          },
          tbb::simple_partitioner());
    });
    // What each worker still holds (fewer than a hand-over's worth), once all have finished
    // or stopped: from this thread, the store's Commit being thread-safe.
    for (Worker* w : workers) {
      std::lock_guard<std::mutex> g(w->mu);
      hand_over(*w);
    }
    {
      std::lock_guard<std::mutex> g(done_mu);
      finished.store(true);
    }
    done_cv.notify_all();
  });

  const auto tick =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(opt.tick_seconds));
  while (!finished.load()) {
    {
      std::unique_lock<std::mutex> g(done_mu);
      done_cv.wait_for(g, tick, [&] { return finished.load(); });
    }
    if (finished.load()) break;
    // Points a worker holds while it computes a long one are handed over from here once they
    // have waited flush_seconds: the bound on what a kill loses does not wait for that point.
    {
      std::lock_guard<std::mutex> r(registry_mu);
      const double now = CoarseSeconds();
      for (const auto& w : registry) {
        std::unique_lock<std::mutex> g(w->mu, std::try_to_lock);
        if (g.owns_lock() && !w->done.empty() && now - w->buffer_start > flush_after) hand_over(*w);
      }
    }
    if (cb.on_tick) cb.on_tick();
  }
  runner.join();
  return evaluated.load();
}

}  // namespace hopstab::jobs
