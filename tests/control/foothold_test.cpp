// Foothold planner (sec. V-C): the touch-down foot position and the nearest-foothold distance,
// checked against the ballistic flight written out independently; one closed-loop step lands on
// a reachable foothold.
#include <gtest/gtest.h>

#include <cmath>

#include "control/foothold_planner.hpp"
#include "models/aslip.hpp"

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
  EXPECT_NEAR(pl.FootX(0.3, s, u, r.extras[models::AslipModel::kTdTime]), xf, 1e-9);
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
  EXPECT_LT(pl.NearestDistance(pl.FootX(0.0, s, u, got.extras[models::AslipModel::kTdTime])), 1e-4);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(u[i], o.apex.lower[i]);
    EXPECT_LE(u[i], o.apex.upper[i]);
  }
}

}  // namespace
}  // namespace hopstab::control
