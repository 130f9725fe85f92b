// control::RunClosedLoop on a toy scalar model whose map is known in closed form:
//   x_{k+1} = a x_k + u_k, step time 1 + x_k, the map fails (kFell) when x_k + u_k < 0,
// with a proportional controller u = -g x (cost = x, iterations = 7) that fails on request.
// The expected values are computed here by hand from these formulas.
#include "control/closed_loop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace hopstab::control {
namespace {

class Toy : public models::Model {
 public:
  explicit Toy(double a) : a_(a) {}
  const models::ModelInfo& Info() const override {
    static const models::ModelInfo i = {"toy",
                                        "",
                                        {{"x", "m", "x"}},
                                        {{"u", "m", "u"}},
                                        {{"other", "1", ""}},
                                        unsigned(models::StandardOutput::kStepTime),
                                        {}};
    return i;
  }
  Vec NominalInput() const override { return Vec::Constant(1, 0.5); }
  models::MapResult Map(const Vec& s, const Vec& u, models::Trajectory* traj) const override {
    models::MapResult r;
    if (traj) {
      traj->names = {"x"};
      traj->t = {0.0, 0.5};
      traj->x = {{s[0]}, {s[0] + u[0]}};
      traj->domain = {0, 1};
    }
    if (s[0] + u[0] < 0) {
      r.status = Status::Fail(Outcome::kFell, "toy fell");
      return r;
    }
    r.next = Vec::Constant(1, a_ * s[0] + u[0]);
    r.extras = {-1.0};
    r.step_time = 1.0 + s[0];
    return r;
  }

 private:
  double a_;
};

class Gain : public Controller {
 public:
  Gain(double g, int fail_at = -1) : g_(g), fail_at_(fail_at) {}
  ControllerState Start(const models::Model&, const Vec& s0) const override {
    ControllerState st;
    st.memory = Vec::Constant(1, s0[0] + 100);  // "desired apex" = s0 + 100
    return st;
  }
  Status Decide(const models::Model&, const Vec& s, ControllerState& st, Vec* u,
                DecisionInfo* info) const override {
    if (st.step == fail_at_) return Status::Fail(Outcome::kOptimizerFailed, "asked to");
    *u = Vec::Constant(1, -g_ * s[0]);
    if (info) {
      info->cost = s[0];
      info->iterations = 7;
    }
    return Status::Ok();
  }

 private:
  double g_;
  int fail_at_;
};

Vec V(double x) { return Vec::Constant(1, x); }

TEST(ClosedLoop, NominalInputTimesAndTrajectory) {
  const Toy m(0.5);
  ClosedLoopOptions o;
  o.n_steps = 3;
  o.record_times = o.record_trajectory = true;
  const ClosedLoopRun r = RunClosedLoop(m, nullptr, V(2.0), o);
  ASSERT_TRUE(r.status.ok());
  // x: 2 -> 1.5 -> 1.25 -> 1.125 (u = 0.5); t: 0, 3, 5.5, 7.75.
  const std::vector<double> x = {2.0, 1.5, 1.25, 1.125}, t = {0, 3, 5.5, 7.75};
  ASSERT_EQ(r.apex.size(), 4u);
  ASSERT_EQ(r.inputs.size(), 3u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_DOUBLE_EQ(r.apex[k][0], x[k]);
    EXPECT_DOUBLE_EQ(r.t[k], t[k]);
  }
  // Samples at 0 and 0.5 s after each apex, times from apex 0.
  ASSERT_EQ(r.traj.t.size(), 6u);
  EXPECT_DOUBLE_EQ(r.traj.t[3], 3.5);
  EXPECT_DOUBLE_EQ(r.traj.x[2][0], 1.5);
  EXPECT_TRUE(r.desired.empty());  // not asked for
}

TEST(ClosedLoop, FailedMapStepRecordsItsInputButNoApex) {
  // u = -1.5 x: x0 + u0 = -0.5 x0 < 0, the first step fails.
  const Toy m(0.5);
  const Gain c(1.5);
  ClosedLoopOptions o;
  o.n_steps = 5;
  o.record_times = o.record_trajectory = o.record_decisions = true;
  const ClosedLoopRun r = RunClosedLoop(m, &c, V(2.0), o);
  EXPECT_EQ(r.status.code, Outcome::kFell);
  ASSERT_EQ(r.apex.size(), 1u);
  ASSERT_EQ(r.inputs.size(), 1u);  // the input that led to the failure
  EXPECT_DOUBLE_EQ(r.inputs[0][0], -3.0);
  EXPECT_EQ(r.cost.size(), 1u);
  EXPECT_DOUBLE_EQ(r.cost[0], 2.0);
  EXPECT_EQ(r.iterations[0], 7);
  EXPECT_EQ(r.t.size(), 1u);
  EXPECT_EQ(r.traj.t.size(), 2u);  // what the failed step produced
}

TEST(ClosedLoop, FailedDecisionRecordsNothingForItsStep) {
  const Toy m(1.0);
  const Gain c(0.5, 2);
  ClosedLoopOptions o;
  o.n_steps = 5;
  o.record_decisions = true;
  o.desired = [](const ControllerState& st) { return st.memory; };
  const ClosedLoopRun r = RunClosedLoop(m, &c, V(4.0), o);
  EXPECT_EQ(r.status.code, Outcome::kOptimizerFailed);
  // x: 4 -> 2 -> 1, then the decision at apex 2 fails.
  ASSERT_EQ(r.apex.size(), 3u);
  EXPECT_DOUBLE_EQ(r.apex[2][0], 1.0);
  EXPECT_EQ(r.inputs.size(), 2u);
  ASSERT_EQ(r.desired.size(), 2u);
  EXPECT_DOUBLE_EQ(r.desired[1][0], 104.0);
}

TEST(ClosedLoop, FirstOffsetIsUnforeseenAndReplanSeesTheTruth) {
  // The controller decides u0 = -0.5 * 2 = -1 from s0 = 2; the plant steps from 2 + 1 = 3.
  const Toy m(1.0);
  const Gain c(0.5);
  const Vec off = V(1.0);
  ClosedLoopOptions o;
  o.n_steps = 2;
  o.first_offset = &off;
  std::vector<double> seen;
  ClosedLoopRun r = RunClosedLoop(m, &c, V(2.0), o);
  ASSERT_TRUE(r.status.ok());
  EXPECT_DOUBLE_EQ(r.apex[0][0], 3.0);
  EXPECT_DOUBLE_EQ(r.apex[1][0], 2.0);  // 3 - 1
  EXPECT_DOUBLE_EQ(r.apex[2][0], 1.0);  // 2 - 0.5 * 2
  o.replan = [&seen](const Vec& s, Vec& u) {
    seen.push_back(s[0]);
    u[0] = -s[0] / 2;
  };
  r = RunClosedLoop(m, &c, V(2.0), o);
  ASSERT_EQ(seen.size(), 1u);  // only once the offset is applied
  EXPECT_DOUBLE_EQ(seen[0], 3.0);
  EXPECT_DOUBLE_EQ(r.inputs[0][0], -1.5);
  EXPECT_DOUBLE_EQ(r.apex[1][0], 1.5);
}

TEST(ClosedLoop, PerStepDisturbanceSeparatesBeliefFromTruth) {
  const Toy m(1.0);
  const Gain c(0.5);
  StepDisturbance d;
  d.actual = {V(1.0), V(-1.0)};
  d.believed = {V(3.0), V(0.0)};
  ClosedLoopOptions o;
  o.n_steps = 2;
  o.per_step = &d;
  const ClosedLoopRun r = RunClosedLoop(m, &c, V(2.0), o);
  EXPECT_EQ(r.status.code, Outcome::kFell);
  // Step 0: decides from 2 + 3 = 5 (u = -2.5), plant from 2 + 1 = 3 -> 0.5.
  // Step 1: decides from 0.5 (u = -0.25), plant from 0.5 - 1 = -0.5: x + u < 0 fails.
  EXPECT_DOUBLE_EQ(r.apex[0][0], 2.0);
  EXPECT_DOUBLE_EQ(r.apex[1][0], 0.5);
  EXPECT_DOUBLE_EQ(r.inputs[1][0], -0.25);
  EXPECT_EQ(r.apex.size(), 2u);
  EXPECT_EQ(r.inputs.size(), 2u);
}

}  // namespace
}  // namespace hopstab::control
