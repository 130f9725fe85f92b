// The generic closed-loop analyses `convergence` and `recovery` through the registries, the way
// the job runner calls them, on the active SLIP.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "../support/run_point.hpp"
#include "analyses/analysis.hpp"
#include "models/registry.hpp"

namespace hopstab::analyses {
namespace {

using Point = test_support::PointResult;

// The generic analyses on the active SLIP at gamma = 20 (Table I's other values).
Point RunPoint(const std::string& analysis, const std::map<std::string, double>& a) {
  return test_support::RunPoint(analysis, "aslip", {{"gamma", 20.0}}, a);
}

constexpr int kApex = 1, kNumerical = 2, kGiven = 1, kState = 1;

TEST(Convergence, ExactInnerModelHoldsTheApex) {
  // Steady hopping at (1.6 m, 1.8 m/s) is reachable; with the plant's own map inside, every
  // apex is the desired one to the optimiser's stop cost (1e-6 %, i.e. 1e-8 m).
  const Point p = RunPoint("convergence", {{"y", 1.6},
                                           {"xdot", 1.8},
                                           {"controller", kApex},
                                           {"inner_map", kNumerical},
                                           {"n_steps", 3}});
  ASSERT_TRUE(p.status.ok()) << p.status.message;
  EXPECT_EQ(p("n_valid"), 4);
  for (int k = 1; k <= 3; ++k) {
    EXPECT_NEAR(p("apex_y", k), 1.6, 1e-7);
    EXPECT_NEAR(p("apex_xdot", k), 1.8, 1e-7);
    const double j = 100 * std::hypot(p("apex_y", k) - 1.6, p("apex_xdot", k) - 1.8);
    EXPECT_NEAR(p("J", k), j, 1e-12);
    EXPECT_LE(p("J_predicted", k - 1), 1e-6);
  }
}

TEST(Convergence, GivenTargetIsReached) {
  const Point p = RunPoint("convergence", {{"y", 1.6},
                                           {"xdot", 1.8},
                                           {"controller", kApex},
                                           {"inner_map", kNumerical},
                                           {"target", kGiven},
                                           {"target_y", 1.7},
                                           {"target_xdot", 1.9},
                                           {"n_steps", 2}});
  ASSERT_TRUE(p.status.ok()) << p.status.message;
  EXPECT_NEAR(p("error_y", 0), -0.1, 1e-12);
  EXPECT_NEAR(p("apex_y", 2), 1.7, 1e-7);
  EXPECT_NEAR(p("apex_xdot", 2), 1.9, 1e-7);
}

TEST(Recovery, TerrainDropIsAnApexOffsetAndIsRecovered) {
  const double h = -0.3;
  const Point p = RunPoint("recovery", {{"y", 1.8},
                                        {"xdot", 1.5},
                                        {"controller", kApex},
                                        {"inner_map", kNumerical},
                                        {"terrain_step", h},
                                        {"n_steps", 10}});
  ASSERT_TRUE(p.status.ok()) << p.status.message;
  EXPECT_DOUBLE_EQ(p("apex_y", 0), 1.8 - h);  // apex 0 measured from the new ground
  EXPECT_DOUBLE_EQ(p("pe_y", 0), 100 * 0.3);
  EXPECT_EQ(p("recovered"), 1);
  const int k = int(p("steps_to_recover"));
  ASSERT_GE(k, 1);
  for (int j = k; j <= 10; ++j) EXPECT_LE(p("error", j), 1.0);
  EXPECT_GT(p("error", k - 1), 1.0);
}

TEST(Recovery, ReplanOfLc2NeverWorsensTheFirstStep) {
  // With the plant's map inside, the re-plan minimises J of apex 1 over l_c2 starting from the
  // flat-ground choice, so apex 1 can only get closer; theta_td and l_c1 stay as decided.
  for (double h : {-0.3, 0.2}) {
    std::map<std::string, double> a{
        {"y", 1.8},          {"xdot", 1.5},     {"controller", kApex}, {"inner_map", kNumerical},
        {"terrain_step", h}, {"error_norm", 1}, {"n_steps", 2}};
    const Point off = RunPoint("recovery", a);
    a["replan"] = 1;
    const Point on = RunPoint("recovery", a);
    ASSERT_TRUE(off.status.ok() && on.status.ok());
    EXPECT_EQ(on("input_theta_td", 0), off("input_theta_td", 0));
    EXPECT_EQ(on("input_l_c1", 0), off("input_l_c1", 0));
    EXPECT_LE(on("error", 1), off("error", 1)) << h;
    const double j = 100 * std::hypot(on("apex_y", 1) - 1.8, on("apex_xdot", 1) - 1.5);
    EXPECT_NEAR(on("error", 1), j, 1e-9);
  }
}

TEST(Recovery, RoughTerrainIsSeededAndReproducible) {
  const std::map<std::string, double> a{
      {"y", 1.5},          {"xdot", 2.0},      {"controller", kApex},
      {"perturbation", 2}, {"rough_max", 0.1}, {"estimate_error", 0.02},
      {"n_steps", 4},      {"error_norm", 1}};
  const Point p1 = RunPoint("recovery", a), p2 = RunPoint("recovery", a);
  ASSERT_TRUE(p1.status.ok()) << p1.status.message;
  EXPECT_EQ(p1.f.at("apex_y"), p2.f.at("apex_y"));
  EXPECT_EQ(p1.f.at("input_theta_td"), p2.f.at("input_theta_td"));
  // The ground moved: apex heights relative to it differ from a flat-ground run.
  std::map<std::string, double> flat = a;
  flat["rough_max"] = 0.0;
  flat["estimate_error"] = 0.0;
  EXPECT_NE(RunPoint("recovery", flat).f.at("apex_y"), p1.f.at("apex_y"));
}

TEST(Recovery, StateOffsetWithoutPerturbationRecoversAtOnce) {
  const Point p = RunPoint("recovery", {{"y", 1.5},
                                        {"xdot", 2.0},
                                        {"controller", kApex},
                                        {"inner_map", kNumerical},
                                        {"perturbation", kState},
                                        {"offset_xdot", 0.0},
                                        {"n_steps", 3}});
  ASSERT_TRUE(p.status.ok());
  EXPECT_EQ(p("steps_to_recover"), 1);
  EXPECT_EQ(p("apex_y", 0), 1.5);
}

TEST(Recovery, UncheckedComponentsDoNotCountInTheError) {
  // check_xdot = 0: the error is PE_y alone, for both norms; pe_xdot is still stored.
  for (double norm : {0.0, 1.0}) {
    const Point p = RunPoint("recovery", {{"y", 1.8},
                                          {"xdot", 1.5},
                                          {"controller", kApex},
                                          {"inner_map", kNumerical},
                                          {"terrain_step", -0.3},
                                          {"error_norm", norm},
                                          {"check_xdot", 0},
                                          {"n_steps", 3}});
    ASSERT_TRUE(p.status.ok()) << p.status.message;
    for (int k = 0; k <= 3; ++k) {
      EXPECT_EQ(p("error", k), p("pe_y", k));
      EXPECT_EQ(p("pe_xdot", k), 100 * std::fabs(p("apex_xdot", k) - 1.5));
    }
  }
}

}  // namespace
}  // namespace hopstab::analyses
