// The sea_leg model through the Model interface: the section round trip, a map step from the
// standard apex (touch-down after free fall of the foot clearance, since in flight from rest
// every body falls with g and the springs stay at rest), failures as statuses.
#include "packages/sea_leg/model.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hopstab::sea_leg {
namespace {

SeaLegModelParams Params() {
  SeaLegModelParams p;
  p.hip_d = 1.0;
  p.speed_matching = false;
  p.adapt_jumps = 3;
  return p;
}

TEST(SeaLegModel, SectionRoundTrip) {
  models::Vec s(9);
  s << 0.5, 0.6, 1.2, 0.1, -0.2, 0.61, 0.3, 1.19, -0.4;
  EXPECT_EQ((SeaLegModel::ToSection(SeaLegModel::FromSection(s)) - s).norm(), 0.0);
  EXPECT_EQ(SeaLegModel::FromSection(s)[kYd], 0.0);
}

TEST(SeaLegModel, TouchDownAfterFreeFallOfTheClearance) {
  const SeaLegModelParams p = Params();
  hybrid::IntegratorOptions o;
  SeaLegModel m(p, o);
  ASSERT_TRUE(m.build_status().ok()) << m.build_status().message;
  const double h = 0.08;
  const State x = StartApex(m.leg(), p, h);
  const models::MapResult r = m.Map(SeaLegModel::ToSection(x), models::Vec(0));
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  EXPECT_NEAR(r.td_time, std::sqrt(2 * h / p.g), 1e-9);
  EXPECT_GT(r.stance_time, 0.0);
  EXPECT_GT(r.step_time, r.td_time + r.stance_time);
  EXPECT_GT(r.extras[SeaLegModel::kApexClearance], 0.0);
  EXPECT_TRUE(std::isnan(r.step_length));  // 1-D model
}

TEST(SeaLegModel, FootBelowTheGroundAtApexIsAStatusNotACrash) {
  SeaLegModel m(Params(), hybrid::IntegratorOptions{});
  State x = StartApex(m.leg(), Params(), 0.05);
  x[kY] -= 0.1;
  const models::MapResult r = m.Map(SeaLegModel::ToSection(x), models::Vec(0));
  EXPECT_EQ(r.status.code, Outcome::kNoTouchdown);
}

}  // namespace
}  // namespace hopstab::sea_leg
