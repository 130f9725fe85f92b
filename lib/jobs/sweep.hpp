// The sweep: the points a run still has to compute, fanned across a oneTBB arena; each worker
// evaluates points with its own evaluator and hands them, in batches, to a callback (the
// result store). It knows nothing about files, jobs or analyses.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "common/status.hpp"

namespace hopstab::jobs {

// Grid indices a run visits, in order: first, first + stride, ... (every point, or a shard's
// round-robin share) without storing them, or an explicit list (what a resume has left).
class PointList {
 public:
  static PointList Strided(std::uint64_t first, std::uint64_t stride, std::uint64_t npoints);
  static PointList Listed(std::vector<std::uint64_t> list);
  std::uint64_t size() const { return count_; }
  std::uint64_t operator[](std::uint64_t k) const {
    return list_.empty() ? first_ + k * stride_ : list_[k];
  }

 private:
  std::uint64_t first_ = 0, stride_ = 1, count_ = 0;
  std::vector<std::uint64_t> list_;
};

// Finished points of one worker, not yet stored: per point its index, status and payload
// (`payload_size` doubles each, in the result layout's order).
struct FinishedPoints {
  std::vector<std::uint64_t> index;
  std::vector<std::int32_t> status;
  std::vector<double> payload;
  std::vector<char> scratch;  // for the consumer (the store encodes journal records here)
  size_t size() const { return index.size(); }
  bool empty() const { return index.empty(); }
  void clear() {
    index.clear();
    status.clear();
    payload.clear();
  }
};

// Computes points for one worker thread; owns that thread's scratch (e.g. a model cache).
class PointEvaluator {
 public:
  virtual ~PointEvaluator() = default;
  // Computes point `index` into `payload` (its size is the sweep's payload size; contents on
  // entry are unspecified) and returns its outcome. Must not throw. kCancelled means "not
  // computed" (a stop cut it short): the sweep drops the point and stops.
  virtual Outcome Evaluate(std::uint64_t index, double* payload) = 0;
};

// A worker hands its finished points over (to the store, which journals them: what a kill
// loses is what was not yet handed over) once it holds `handover_points` points or
// `handover_bytes` of payload, or once its oldest has waited `flush_seconds` (checked after
// each point, and every tick_seconds by the calling thread while the worker is busy with a
// long point), and when the sweep ends. A kill thus loses at most about flush_seconds +
// tick_seconds of each worker's finished points, and never more than handover_points points
// (or handover_bytes of payload) per worker, plus the points in progress. Hand-overs do not
// follow the scheduling chunks. Each costs the store a write per result field and a journal
// append (15 system calls for a SLIP map) whatever its size: against 1 MB hand-overs
// (9,363 points of a SLIP map), 512-point ones made the 2-thread 1000 x 1000 SLIP map 19 %
// slower than the maps alone instead of 12 %, and one per 64-point chunk 27 %
// (docs/PERFORMANCE.md, issue 17). For cheap points the larger batch is still only
// milliseconds of work (40 ms for that map).
struct SweepOptions {
  int threads = 1;
  std::uint64_t chunk = 64;                // points per scheduling chunk
  std::uint64_t handover_points = 16384;   // see above
  std::uint64_t handover_bytes = 1 << 20;  // payload
  double flush_seconds = 0.25;             // expensive points go one by one
  double tick_seconds = 0.2;               // period of `on_tick` on the calling thread
};

struct SweepCallbacks {
  std::function<std::unique_ptr<PointEvaluator>()> make_evaluator;  // once per worker thread
  std::function<void(FinishedPoints&)> on_finished;  // concurrently from the workers; it may
                                                     // keep or clear the batch's contents
  std::function<bool()> stop;                        // polled before each point
  std::function<void()> on_tick;                     // while the workers run (may be empty)
};

// Evaluates `todo` on `opt.threads` threads until done or `stop()`; returns how many points
// were evaluated and handed to `on_finished`.
std::uint64_t RunSweep(const PointList& todo, size_t payload_size, const SweepOptions& opt,
                       const SweepCallbacks& cb);

}  // namespace hopstab::jobs
