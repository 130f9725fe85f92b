// The sweep's hand-over rule (jobs/sweep.hpp): what a kill can lose is what a worker has not
// handed over, so every batch must respect the point, byte and time limits, every point must
// be handed over exactly once (at the end too, and after a stop), and hand-overs must not be
// cut at the scheduling chunks' ends.
#include "jobs/sweep.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace hopstab::jobs {
namespace {

// Writes the index into every payload double; sleeps `sleep_ms` per point.
class IndexEvaluator : public PointEvaluator {
 public:
  explicit IndexEvaluator(int sleep_ms) : sleep_ms_(sleep_ms) {}
  Outcome Evaluate(std::uint64_t index, double* payload) override {
    if (sleep_ms_) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms_));
    payload[0] = double(index);
    return Outcome::kOk;
  }

 private:
  int sleep_ms_;
};

struct Handed {
  std::vector<size_t> batch_sizes;
  std::vector<std::uint64_t> indices;
};

Handed Sweep(
    std::uint64_t n, size_t payload, const SweepOptions& opt, int sleep_ms = 0,
    std::function<bool()> stop = [] { return false; }) {
  Handed h;
  std::mutex mu;
  SweepCallbacks cb;
  cb.make_evaluator = [&] { return std::make_unique<IndexEvaluator>(sleep_ms); };
  cb.on_finished = [&](FinishedPoints& p) {
    std::lock_guard<std::mutex> g(mu);
    h.batch_sizes.push_back(p.size());
    for (size_t k = 0; k < p.size(); ++k) {
      h.indices.push_back(p.index[k]);
      EXPECT_EQ(p.payload[k * payload], double(p.index[k]));
    }
    p.clear();
  };
  cb.stop = stop;
  const std::uint64_t done = RunSweep(PointList::Strided(0, 1, n), payload, opt, cb);
  EXPECT_EQ(done, h.indices.size());
  return h;
}

void ExpectEveryPointOnce(Handed& h, std::uint64_t n) {
  std::sort(h.indices.begin(), h.indices.end());
  ASSERT_EQ(h.indices.size(), n);
  for (std::uint64_t i = 0; i < n; ++i) ASSERT_EQ(h.indices[i], i);
}

TEST(Sweep, BatchesHoldAtMostTheHandOverCountAndEveryPointArrivesOnce) {
  for (int threads : {1, 2}) {
    SweepOptions opt;
    opt.threads = threads;
    opt.chunk = 7;
    opt.handover_points = 5;
    Handed h = Sweep(1003, 1, opt);
    ExpectEveryPointOnce(h, 1003);
    EXPECT_LE(*std::max_element(h.batch_sizes.begin(), h.batch_sizes.end()), 5u);
  }
}

TEST(Sweep, HandOversAreNotCutAtChunkEnds) {
  // One thread, chunks of 4, hand-overs of 100: 1000 points arrive in 10 batches of 100
  // (cut at each chunk's end they were 250 batches of 4).
  SweepOptions opt;
  opt.threads = 1;
  opt.chunk = 4;
  opt.handover_points = 100;
  Handed h = Sweep(1000, 1, opt);
  ExpectEveryPointOnce(h, 1000);
  EXPECT_EQ(h.batch_sizes, std::vector<size_t>(10, 100));
}

TEST(Sweep, TheRestIsHandedOverAtTheEnd) {
  SweepOptions opt;
  opt.threads = 1;
  opt.handover_points = 100;
  Handed h = Sweep(250, 1, opt);
  ExpectEveryPointOnce(h, 250);
  EXPECT_EQ(h.batch_sizes, (std::vector<size_t>{100, 100, 50}));
}

TEST(Sweep, LargePayloadsAreHandedOverByBytes) {
  // 1000 doubles (8 kB) per point, a 20 kB limit: a batch is handed over at its third point.
  SweepOptions opt;
  opt.threads = 1;
  opt.handover_points = 100;
  opt.handover_bytes = 20000;
  Handed h = Sweep(30, 1000, opt);
  ExpectEveryPointOnce(h, 30);
  EXPECT_EQ(h.batch_sizes, std::vector<size_t>(10, 3));
}

TEST(Sweep, SlowPointsAreHandedOverByTime) {
  // 20 ms points, a 50 ms limit: no batch waits for the 100-point count.
  SweepOptions opt;
  opt.threads = 1;
  opt.handover_points = 100;
  opt.flush_seconds = 0.05;
  Handed h = Sweep(20, 1, opt, 20);
  ExpectEveryPointOnce(h, 20);
  EXPECT_LE(*std::max_element(h.batch_sizes.begin(), h.batch_sizes.end()), 6u);
  EXPECT_GE(h.batch_sizes.size(), 4u);
}

// Fast points, then one slow one: the fast ones are handed over while it runs.
class SlowLastEvaluator : public PointEvaluator {
 public:
  Outcome Evaluate(std::uint64_t index, double* payload) override {
    if (index == 2) std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    payload[0] = double(index);
    return Outcome::kOk;
  }
};

TEST(Sweep, PointsWaitingBehindALongPointAreHandedOverMeanwhile) {
  SweepOptions opt;
  opt.threads = 1;
  opt.handover_points = 100;
  opt.flush_seconds = 0.1;
  opt.tick_seconds = 0.05;
  std::mutex mu;
  std::vector<std::pair<double, size_t>> batches;  // (seconds since the start, points)
  const auto t0 = std::chrono::steady_clock::now();
  SweepCallbacks cb;
  cb.make_evaluator = [] { return std::make_unique<SlowLastEvaluator>(); };
  cb.on_finished = [&](FinishedPoints& p) {
    std::lock_guard<std::mutex> g(mu);
    batches.emplace_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), p.size());
    p.clear();
  };
  cb.stop = [] { return false; };
  EXPECT_EQ(RunSweep(PointList::Strided(0, 1, 3), 1, opt, cb), 3u);
  ASSERT_EQ(batches.size(), 2u);
  EXPECT_EQ(batches[0].second, 2u);
  EXPECT_LT(batches[0].first, 1.0);  // long before the slow point's 1.5 s
  EXPECT_EQ(batches[1].second, 1u);
}

TEST(Sweep, PointsFinishedBeforeAStopAreHandedOver) {
  SweepOptions opt;
  opt.threads = 2;
  opt.handover_points = 1000;
  std::atomic<int> polls{0};
  Handed h = Sweep(100000, 1, opt, 0, [&] { return polls.fetch_add(1) >= 300; });
  // Every point evaluated was handed over (RunSweep's count equals the points received:
  // checked in Sweep), none twice, and the stop came before the end.
  std::sort(h.indices.begin(), h.indices.end());
  EXPECT_TRUE(std::adjacent_find(h.indices.begin(), h.indices.end()) == h.indices.end());
  EXPECT_GT(h.indices.size(), 0u);
  EXPECT_LT(h.indices.size(), 100000u);
}

}  // namespace
}  // namespace hopstab::jobs
