// The engine's stop-token and deadline polls (common/cancel.hpp): a simulation that would run
// for a long time ends with kCancelled / kWallTimeLimit within one poll interval.
#include "common/cancel.hpp"

#include <gtest/gtest.h>

#include <chrono>

#include "hybrid/engine.hpp"

namespace hopstab::hybrid {
namespace {

// x' = 1 with a guard that never fires: only a cap ends it.
struct Drift {
  static constexpr int kDim = 1;
  using State = std::array<double, 1>;
  void Flow(int, double, const State&, State& d) const { d[0] = 1.0; }
  int NumGuards(int) const { return 1; }
  GuardDirection Direction(int, int) const { return GuardDirection::kRising; }
  double GuardValue(int, int, double, const State& x) const { return x[0] - 1e30; }
  Jump OnGuard(int, int, double, State&) const { return Jump::Stop(Outcome::kSectionReached); }
};

IntegratorOptions Long() {  // a hundred million tiny steps: minutes without a poll
  IntegratorOptions o;
  o.max_step = 1e-9;
  o.max_steps = 100000000;
  o.t_max = 1e9;
  return o;
}

TEST(Cancel, StopRequestEndsTheSimulationAtTheFirstPoll) {
  cancel::RequestStop(15);
  const auto r = Simulate(Drift{}, 0, 0.0, {0.0}, Long());
  cancel::ClearStopForTest();
  EXPECT_EQ(r.outcome, Outcome::kCancelled);
  EXPECT_EQ(r.steps, 0);  // polled before the first step
}

TEST(Cancel, DeadlineEndsTheSimulationWithinAPollInterval) {
  const cancel::PointDeadline deadline(0.05);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = Simulate(Drift{}, 0, 0.0, {0.0}, Long());
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.outcome, Outcome::kWallTimeLimit);
  EXPECT_TRUE(deadline.Hit());
  EXPECT_FALSE(deadline.StopSeen());
  EXPECT_EQ(r.steps % cancel::kPollSteps, 0);
  EXPECT_LT(dt, 1.0);  // 0.05 s plus at most one poll interval (about a millisecond)
}

TEST(Cancel, NoDeadlineNoStopRunsToTheCap) {
  IntegratorOptions o = Long();
  o.max_steps = 5000;
  const cancel::PointDeadline none(std::numeric_limits<double>::infinity());
  const auto r = Simulate(Drift{}, 0, 0.0, {0.0}, o);
  EXPECT_EQ(r.outcome, Outcome::kStepLimit);
  EXPECT_EQ(r.steps, 5000);
  EXPECT_FALSE(none.Hit());
}

TEST(Cancel, FirstStopRequestIsKept) {
  cancel::RequestStop(2);
  cancel::RequestStop(15);
  EXPECT_EQ(cancel::StopSignal(), 2);
  cancel::ClearStopForTest();
  EXPECT_FALSE(cancel::StopRequested());
}

}  // namespace
}  // namespace hopstab::hybrid
