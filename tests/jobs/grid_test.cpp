// Grid axes: parsing, units, point order, seeded random samples.
#include "jobs/grid.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/errors.hpp"

namespace hopstab::jobs {
namespace {

TEST(Grid, LinspaceWithUnitsAndExactEndpoints) {
  Axis a = ParseAxis("j.ini", "model.theta_td", "linspace(100, 130, 31) deg", GridMode::kCartesian);
  ASSERT_EQ(a.values.size(), 31u);
  EXPECT_DOUBLE_EQ(a.values.front(), 100 * M_PI / 180);
  EXPECT_DOUBLE_EQ(a.values.back(), 130 * M_PI / 180);
  EXPECT_NEAR(a.values[10], 110 * M_PI / 180, 1e-15);
  EXPECT_EQ(a.unit, "deg");
}

TEST(Grid, ExplicitListWithTrailingUnit) {
  Axis a = ParseAxis("j.ini", "analysis.y", "100, 110, 120 cm", GridMode::kCartesian);
  ASSERT_EQ(a.values.size(), 3u);
  EXPECT_DOUBLE_EQ(a.values[2], 1.2);
}

TEST(Grid, CartesianOrderIsRowMajor) {
  Grid g;
  g.axes.push_back(ParseAxis("j", "model.a", "1, 2", GridMode::kCartesian));
  g.axes.push_back(ParseAxis("j", "model.b", "10, 20, 30", GridMode::kCartesian));
  ASSERT_EQ(g.Size(), 6u);
  EXPECT_EQ(g.Shape(), (std::vector<std::uint64_t>{2, 3}));
  EXPECT_EQ(g.Value(4, 0), 2);  // index 4 = (1, 1) -> a = 2, b = 20
  EXPECT_EQ(g.Value(4, 1), 20);
}

TEST(Grid, RandomSamplesAreSeededAndInBounds) {
  auto make = [](std::uint64_t seed) {
    Grid g;
    g.mode = GridMode::kRandom;
    g.samples = 1000;
    g.seed = seed;
    g.axes.push_back(ParseAxis("j", "model.gamma", "uniform(20, 200)", GridMode::kRandom));
    g.Expand();
    return g;
  };
  Grid a = make(1), b = make(1), c = make(2);
  double mean = 0;
  for (std::uint64_t i = 0; i < 1000; ++i) {
    EXPECT_EQ(a.Value(i, 0), b.Value(i, 0));
    EXPECT_GE(a.Value(i, 0), 20);
    EXPECT_LT(a.Value(i, 0), 200);
    mean += a.Value(i, 0) / 1000;
  }
  EXPECT_NE(a.Value(0, 0), c.Value(0, 0));
  // Uniform on [20, 200): mean 110, standard error 52 / sqrt(1000) = 1.6.
  EXPECT_NEAR(mean, 110, 6);
}

TEST(Grid, MalformedAxesAreConfigErrors) {
  for (const char* bad :
       {"linspace(1, 2)", "linspace(1, 2, 0)", "linspace(1, 2, 2.5)", "linspace(1, 2, 3",
        "logspace(1, 2, 3)", "1, , 3", "1, x, 3", "linspace(1, 2, 3) furlong", "nan, 1"}) {
    EXPECT_THROW(ParseAxis("j.ini", "model.gamma", bad, GridMode::kCartesian), ConfigError) << bad;
  }
  EXPECT_THROW(ParseAxis("j.ini", "other.gamma", "1, 2", GridMode::kCartesian), ConfigError);
  EXPECT_THROW(ParseAxis("j.ini", "model.gamma", "uniform(1, 2)", GridMode::kCartesian),
               ConfigError);
  EXPECT_THROW(ParseAxis("j.ini", "model.gamma", "uniform(2, 1)", GridMode::kRandom), ConfigError);
}

// A linspace parsed without materialising (LoadJob sizes the job first) has its length and
// end points at once and, materialised, the same values bit for bit as an eager parse.
TEST(Grid, LazyLinspaceCountsFirstAndMaterialisesTheSameValues) {
  const Axis eager =
      ParseAxis("j.ini", "model.theta_td", "linspace(100, 130, 31) deg", GridMode::kCartesian);
  Axis lazy = ParseAxis("j.ini", "model.theta_td", "linspace(100, 130, 31) deg",
                        GridMode::kCartesian, UINT64_MAX, false);
  EXPECT_TRUE(lazy.values.empty());
  EXPECT_EQ(lazy.Count(), 31u);
  EXPECT_EQ(lazy.First(), eager.values.front());
  EXPECT_EQ(lazy.Last(), eager.values.back());
  lazy.Materialise();
  EXPECT_EQ(lazy.values, eager.values);
  EXPECT_EQ(lazy.Count(), 31u);
  // 1e9 values are counted, not allocated.
  const Axis big = ParseAxis("j.ini", "model.gamma", "linspace(1, 2, 1e9)", GridMode::kCartesian,
                             UINT64_MAX, false);
  EXPECT_EQ(big.Count(), 1000000000u);
  EXPECT_EQ(big.values.capacity(), 0u);
  // A list longer than the cap is refused before it is split.
  EXPECT_THROW(ParseAxis("j.ini", "model.gamma", "1, 2, 3", GridMode::kCartesian, 2), ConfigError);
}

}  // namespace
}  // namespace hopstab::jobs
