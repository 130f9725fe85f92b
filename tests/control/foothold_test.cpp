// Foothold planner (sec. V-C): the touch-down foot position and the nearest-foothold distance,
// checked against the ballistic flight written out independently; one closed-loop step lands on
// a reachable foothold; a three-step sequence made by known inputs is hit with the numerical map;
// N = 1 is the one-step problem (cost written out, no worse than a grid search); the plan box
// penalty; the `foothold` analysis: seeded footholds, determinism with cpu_time = off, failure
// handling (stop / reinit), predictions and CPU time recorded.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "../support/run_point.hpp"
#include "analyses/analysis.hpp"
#include "control/foothold_planner.hpp"
#include "models/registry.hpp"
#include "packages/aslip/aslip.hpp"

namespace hopstab::control {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

models::AslipParams Table1() {
  models::AslipParams p;
  p.k = 20 * p.mass * p.g / p.l0;
  p.theta_td = 103 * kDeg;
  return p;
}

FootholdOptions Opts(std::vector<double> feet, int horizon, InnerMap inner) {
  FootholdOptions o;
  o.apex.inner = inner;
  o.apex.lower = Vec(3);
  o.apex.upper = Vec(3);
  o.apex.lower << 85 * kDeg, -0.05, -0.05;
  o.apex.upper << 170 * kDeg, 0.05, 0.05;
  o.apex.scale = Vec::Ones(2);
  o.apex.max_evals = 2000;
  o.horizon = horizon;
  o.footholds = std::move(feet);
  return o;
}

TEST(Foothold, FootPositionIsTheBallisticTouchDown) {
  hybrid::IntegratorOptions io;
  const models::AslipModel m(Table1(), io);
  const FootholdPlanner pl(Opts({0.5, 1.5}, 1, InnerMap::kNumerical), m, "test");
  Vec s(2), u(3);
  s << 1.5, 1.8;
  u << 104 * kDeg, 0.01, 0.02;
  const models::MapResult r = m.MapNumerical(s, u);
  ASSERT_TRUE(r.status.ok()) << int(r.status.code) << r.status.message;
  const double t = std::sqrt(2.0 * (1.5 - std::sin(104 * kDeg)) / 9.81);
  const double xf = 0.3 + 1.8 * t - std::cos(104 * kDeg);  // foot ahead of the mass
  EXPECT_NEAR(pl.FootX(0.3, s, u, r.td_time), xf, 1e-9);
  EXPECT_DOUBLE_EQ(pl.NearestDistance(0.7), 0.2);
  EXPECT_DOUBLE_EQ(pl.NearestDistance(1.2), 0.3);
  EXPECT_DOUBLE_EQ(pl.NearestDistance(2.0), 0.5);
}

TEST(Foothold, OneStepLandsOnAReachableFoothold) {
  hybrid::IntegratorOptions io;
  io.rtol = io.atol = 1e-10;
  const models::AslipModel m(Table1(), io);
  Vec s(2), ustar(3);
  s << 1.5, 1.8;
  ustar << 104 * kDeg, 0.01, 0.02;
  const models::MapResult r = m.MapNumerical(s, ustar);
  ASSERT_TRUE(r.status.ok()) << int(r.status.code) << r.status.message;
  const double t = std::sqrt(2.0 * (1.5 - std::sin(104 * kDeg)) / 9.81);
  const double target = 1.8 * t - std::cos(104 * kDeg);
  FootholdOptions o = Opts({target}, 1, InnerMap::kNumerical);
  o.w_y = 0.0;
  o.w_xdot = 0.0;
  const FootholdPlanner pl(o, m, "test");
  ControllerState st = pl.Start(m, s);
  Vec u;
  ASSERT_TRUE(pl.Decide(m, s, st, &u, nullptr).ok());
  const models::MapResult got = m.MapNumerical(s, u);
  ASSERT_TRUE(got.status.ok());
  EXPECT_LT(pl.NearestDistance(pl.FootX(0.0, s, u, got.td_time)), 1e-4);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(u[i], o.apex.lower[i]);
    EXPECT_LE(u[i], o.apex.upper[i]);
  }
}

}  // namespace
}  // namespace hopstab::control

// ---- horizon planning, the plan box, and the `foothold` analysis ----

namespace hopstab::control {
namespace {

// The foot of a step from apex (x, s) with input u, written out from the flight: the mass falls
// from y to l0 sin(theta) in t = sqrt(2 (y - l0 sin theta) / g), the foot is at -l0 cos(theta)
// from the mass.
double BallisticFoot(double x, const Vec& s, const Vec& u) {
  const double t = std::sqrt(2.0 * (s[0] - std::sin(u[0])) / 9.81);
  return x + s[1] * t - std::cos(u[0]);
}

TEST(Foothold, ReachableSequenceIsHitWithTheNumericalMap) {
  // Three footholds made by a known input sequence on the plant itself: with the numerical map
  // inside, N = 3 and no height/speed terms a plan with J = 0 exists, so the planner's J is at
  // the optimiser's tolerance and each step of its plan, executed on the plant, lands on an
  // allowed foothold (footholds may be skipped, so not necessarily the known ones).
  hybrid::IntegratorOptions io;
  io.rtol = io.atol = 1e-10;
  const models::AslipModel m(Table1(), io);
  Vec s0(2), ua(3), ub(3), uc(3);
  s0 << 1.5, 1.8;
  ua << 100 * kDeg, 0.02, 0.02;  // -> apex (1.56, 1.82)
  ub << 101 * kDeg, 0.0, -0.01;
  uc << 100 * kDeg, 0.01, 0.0;
  std::vector<double> feet_known;
  Vec s = s0;
  double x = 0;
  for (const Vec* u : {&ua, &ub, &uc}) {
    const models::MapResult r = m.MapNumerical(s, *u);
    ASSERT_TRUE(r.status.ok()) << s.transpose() << " " << r.status.message;
    feet_known.push_back(BallisticFoot(x, s, *u));
    x += r.step_length;
    s = r.next;
  }
  FootholdOptions o = Opts(feet_known, 3, InnerMap::kNumerical);
  o.w_y = 0.0;
  o.w_xdot = 0.0;
  o.apex.max_evals = 3000;
  const FootholdPlanner pl(o, m, "test");
  ControllerState st = pl.Start(m, s0);
  Vec u;
  DecisionInfo info;
  ASSERT_TRUE(pl.Decide(m, s0, st, &u, &info).ok());
  EXPECT_LT(info.cost, 1e-6);  // (1 mm)^2
  s = s0;
  x = 0;
  for (int i = 0; i < 3; ++i) {
    const Vec ui = st.memory.segment(1 + 3 * i, 3);
    const models::MapResult r = m.MapNumerical(s, ui);
    ASSERT_TRUE(r.status.ok());
    EXPECT_LT(pl.NearestDistance(BallisticFoot(x, s, ui)), 1e-3) << i;  // skipping allowed
    x += r.step_length;
    s = r.next;
  }
}

TEST(Foothold, HorizonOneIsTheOneStepProblem) {
  // N = 1: J = d_1^2 + w_y (y_1 - y_des)^2 + w_xdot (xdot_1 - xdot_0)^2 (eq. (17) with one step:
  // xdot_{N-1} is the current apex). The planner's J is that cost of its own input, computed
  // here from the map, and no worse than the best point of a 9 x 5 x 5 grid over the bounds.
  hybrid::IntegratorOptions io;
  const models::AslipModel m(Table1(), io);
  Vec s(2);
  s << 1.45, 1.6;
  FootholdOptions o = Opts({0.9, 1.7, 2.4}, 1, InnerMap::kApproximate);
  o.w_y = 0.8;
  o.w_xdot = 1.0;
  o.y_des = 1.4;
  const FootholdPlanner pl(o, m, "test");
  auto cost = [&](const Vec& u) {
    const models::MapResult r = m.MapApproximate(s, u);
    if (!r.status.ok()) return 1e9;
    const double f = BallisticFoot(0.0, s, u);
    double d = 1e9;
    for (double h : {0.9, 1.7, 2.4}) d = std::min(d, std::fabs(f - h));
    return d * d + 0.8 * std::pow(r.next[0] - 1.4, 2) + std::pow(r.next[1] - 1.6, 2);
  };
  ControllerState st = pl.Start(m, s);
  Vec u;
  DecisionInfo info;
  ASSERT_TRUE(pl.Decide(m, s, st, &u, &info).ok());
  EXPECT_NEAR(info.cost, cost(u), 1e-12);
  double grid_best = 1e9;
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) {
        Vec v(3);
        v << (85 + 85.0 * i / 8) * kDeg, -0.05 + 0.025 * j, -0.05 + 0.025 * k;
        grid_best = std::min(grid_best, cost(v));
      }
  EXPECT_LE(info.cost, grid_best + 1e-9);
}

TEST(Foothold, BoxPenaltyIsTheSquaredDistanceOutside) {
  hybrid::IntegratorOptions io;
  const models::AslipModel m(Table1(), io);
  FootholdOptions o = Opts({1.0}, 1, InnerMap::kApproximate);
  o.state_lower = Vec(2);
  o.state_upper = Vec(2);
  o.state_lower << 1.0, 0.5;
  o.state_upper << 2.5, 3.0;
  o.w_bound = 100.0;
  const FootholdPlanner pl(o, m, "test");
  Vec s(2);
  s << 1.5, 1.0;
  EXPECT_EQ(pl.BoxPenalty(s), 0.0);
  s << 0.9, 0.2;  // 0.1 below in y, 0.3 below in xdot
  EXPECT_NEAR(pl.BoxPenalty(s), 100.0 * (0.01 + 0.09), 1e-12);
  s << 2.7, 3.5;
  EXPECT_NEAR(pl.BoxPenalty(s), 100.0 * (0.04 + 0.25), 1e-12);
}

}  // namespace
}  // namespace hopstab::control

namespace hopstab::analyses {
namespace {

using FootPoint = test_support::PointResult;

// The foothold analysis on the active SLIP at gamma = 20, the integrator's default tolerance.
FootPoint RunFoothold(const std::map<std::string, double>& a, std::uint64_t index,
                      std::uint64_t seed) {
  return test_support::RunPoint("foothold", "aslip", {{"gamma", 20.0}}, a, 1e-8, index, seed);
}

constexpr double kApproximate = 1, kReinit = 1, kCpuOff = 1;

TEST(FootholdAnalysis, FootholdsAreSeededUniformSpacings) {
  const std::map<std::string, double> a = {{"y", 1.4},
                                           {"xdot", 1.5},
                                           {"n_steps", 1},
                                           {"horizon", 1},
                                           {"inner_map", kApproximate},
                                           {"spacing_min", 0.3},
                                           {"spacing_max", 1.0},
                                           {"first_foothold", 0.6},
                                           {"cpu_time", kCpuOff},
                                           {"opt_max_evals", 50}};
  const FootPoint p = RunFoothold(a, 3, 14), q = RunFoothold(a, 3, 14);
  const FootPoint other = RunFoothold(a, 4, 14), other_seed = RunFoothold(a, 3, 15);
  const std::vector<double>& f = p.f.at("footholds");
  ASSERT_GT(f.size(), 100u);
  EXPECT_EQ(f[0], 0.6);
  double lo = 1e9, hi = -1e9, mean = 0;
  for (size_t i = 1; i < f.size(); ++i) {
    const double d = f[i] - f[i - 1];
    lo = std::min(lo, d);
    hi = std::max(hi, d);
    mean += d / double(f.size() - 1);
  }
  EXPECT_GE(lo, 0.3);
  EXPECT_LT(hi, 1.0);
  EXPECT_NEAR(mean, 0.65, 0.35 / std::sqrt(3.0 * double(f.size())) * 5);  // 5 sigma
  EXPECT_EQ(f, q.f.at("footholds"));
  EXPECT_NE(f[1], other.f.at("footholds")[1]);
  EXPECT_NE(f[1], other_seed.f.at("footholds")[1]);
  // Whole results are identical with cpu_time = off.
  for (const auto& kv : p.f) {
    const std::vector<double>& v = q.f.at(kv.first);
    for (size_t i = 0; i < v.size(); ++i)
      if (!(std::isnan(v[i]) && std::isnan(kv.second[i]))) {
        EXPECT_EQ(v[i], kv.second[i]) << kv.first;
      }
  }
}

TEST(FootholdAnalysis, FailuresStopOrReinitialise) {
  // From 0.05 m/s every step goes backwards (the mass cannot vault the leg): with stop the run
  // ends at step 0; with reinit every step is recorded as failed, the apex re-initialised.
  std::map<std::string, double> a = {{"y", 1.4},
                                     {"xdot", 0.05},
                                     {"n_steps", 3},
                                     {"horizon", 2},
                                     {"inner_map", kApproximate},
                                     {"cpu_time", kCpuOff},
                                     {"opt_max_evals", 200}};
  const FootPoint stop = RunFoothold(a, 0, 1);
  EXPECT_FALSE(stop.status.ok());
  EXPECT_EQ(stop("n_valid"), 1);
  EXPECT_EQ(stop("n_failures"), 1);
  EXPECT_EQ(stop("first_failure"), 0);
  EXPECT_NE(stop("step_status", 0), 0);
  EXPECT_TRUE(std::isnan(stop("step_status", 1)));
  a["on_failure"] = kReinit;
  const FootPoint re = RunFoothold(a, 0, 1);
  EXPECT_EQ(int(re.status.code), int(stop.status.code));
  EXPECT_EQ(re("n_failures"), 3);
  EXPECT_EQ(re("n_ok"), 0);
  EXPECT_TRUE(std::isnan(re("mean_error")));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NE(re("step_status", size_t(k)), 0);
    EXPECT_TRUE(std::isnan(re("foothold_error", size_t(k))));
    EXPECT_EQ(re("apex_xdot", size_t(k + 1)), 0.05);  // re-initialised
    EXPECT_EQ(re("apex_x", size_t(k + 1)), 0.0);      // at the same forward position
  }
}

TEST(FootholdAnalysis, ClosedLoopRecordsPredictionsAndCpuTime) {
  const FootPoint p = RunFoothold({{"y", 1.4},
                                   {"xdot", 1.5},
                                   {"n_steps", 3},
                                   {"horizon", 2},
                                   {"inner_map", kApproximate},
                                   {"opt_max_evals", 500}},
                                  0, 18);
  ASSERT_TRUE(p.status.ok()) << p.status.message;
  EXPECT_EQ(p("n_ok"), 3);
  double sum = 0;
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(p("step_status", size_t(k)), 0);
    EXPECT_GT(p("cpu_time", size_t(k)), 0);
    sum += p("foothold_error", size_t(k));
    // The plant's next apex differs from the approximate prediction by model error only
    // (docs/reproduction/aslip.md: a few % here).
    EXPECT_NEAR(p("predicted_xdot", size_t(k)), p("apex_xdot", size_t(k + 1)), 0.3);
    EXPECT_NEAR(p("predicted_y", size_t(k)), p("apex_y", size_t(k + 1)), 0.05);
  }
  EXPECT_NEAR(p("mean_error"), sum / 3, 1e-15);
}

}  // namespace
}  // namespace hopstab::analyses
