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

// Points take `ms` milliseconds each, or only point `only` does (when it is set).
struct Slowness {
  int ms = 0;
  std::int64_t only = -1;
};

// Writes the index into every payload double.
class IndexEvaluator : public PointEvaluator {
 public:
  explicit IndexEvaluator(Slowness slow) : slow_(slow) {}
  Outcome Evaluate(std::uint64_t index, double* payload) override {
    if (slow_.ms && (slow_.only < 0 || std::uint64_t(slow_.only) == index))
      std::this_thread::sleep_for(std::chrono::milliseconds(slow_.ms));
    payload[0] = double(index);
    return Outcome::kOk;
  }

 private:
  Slowness slow_;
};

struct Handed {
  std::vector<size_t> batch_sizes;
  std::vector<double> batch_seconds;  // when each batch arrived, from the start
  std::vector<std::uint64_t> indices;
};

Handed Sweep(
    std::uint64_t n, size_t payload, const SweepOptions& opt, Slowness slow = {},
    std::function<bool()> stop = [] { return false; }) {
  Handed h;
  std::mutex mu;
  const auto t0 = std::chrono::steady_clock::now();
  SweepCallbacks cb;
  cb.make_evaluator = [&] { return std::make_unique<IndexEvaluator>(slow); };
  cb.on_finished = [&](FinishedPoints& p) {
    std::lock_guard<std::mutex> g(mu);
    h.batch_sizes.push_back(p.size());
    h.batch_seconds.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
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
  Handed h = Sweep(20, 1, opt, {20});
  ExpectEveryPointOnce(h, 20);
  EXPECT_LE(*std::max_element(h.batch_sizes.begin(), h.batch_sizes.end()), 6u);
  EXPECT_GE(h.batch_sizes.size(), 4u);
}

TEST(Sweep, PointsWaitingBehindALongPointAreHandedOverMeanwhile) {
  // Two fast points, then one of 1.5 s: the fast ones are handed over while it runs.
  SweepOptions opt;
  opt.threads = 1;
  opt.handover_points = 100;
  opt.flush_seconds = 0.1;
  opt.tick_seconds = 0.05;
  Handed h = Sweep(3, 1, opt, {1500, 2});
  ExpectEveryPointOnce(h, 3);
  ASSERT_EQ(h.batch_sizes, (std::vector<size_t>{2, 1}));
  EXPECT_LT(h.batch_seconds[0], 1.0);  // long before the slow point's 1.5 s
}

TEST(Sweep, PointsFinishedBeforeAStopAreHandedOver) {
  SweepOptions opt;
  opt.threads = 2;
  opt.handover_points = 1000;
  std::atomic<int> polls{0};
  Handed h = Sweep(100000, 1, opt, {}, [&] { return polls.fetch_add(1) >= 300; });
  // Every point evaluated was handed over (RunSweep's count equals the points received:
  // checked in Sweep), none twice, and the stop came before the end.
  std::sort(h.indices.begin(), h.indices.end());
  EXPECT_TRUE(std::adjacent_find(h.indices.begin(), h.indices.end()) == h.indices.end());
  EXPECT_GT(h.indices.size(), 0u);
  EXPECT_LT(h.indices.size(), 100000u);
}

}  // namespace
}  // namespace hopstab::jobs
