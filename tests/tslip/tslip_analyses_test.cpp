// The closed-loop analyses on the TSLIP, against the paper's statements (Sharbafi et al.,
// sec. III): Fig. 4 (VPPC-FP still oscillating ~15 s after a perturbation), Fig. 5 (dead-beat
// settles in under 3 s with the final-fixed-point estimate, a lightly damped oscillation
// without), Fig. 6 (dead-beat recovers from xdot0 = 8 m/s), Fig. 7 (LQR overshoots less), and
// the robustness search against direct closed-loop runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "../support/run_point.hpp"

namespace hopstab {
namespace {
using test_support::PointResult;
using test_support::RunPoint;
constexpr double kDeg = 3.14159265358979323846 / 180;

PointResult Response(double k_tilde, double mu, double r_vpp, double xdot0, double phi0_deg,
                     double controller, double estimate) {
  return RunPoint("response", "tslip", {{"k_tilde", k_tilde}, {"mu", mu}, {"r_vpp", r_vpp}},
                  {{"y", 1.125},
                   {"phi", phi0_deg * kDeg},
                   {"xdot", xdot0},
                   {"phidot", 0},
                   {"n_apex", 40},
                   {"controller", controller},
                   {"estimate_final", estimate}});
}
// max |x - ref| over the time-history samples with t in [t0, t1].
double MaxDev(const PointResult& r, const std::string& comp, double ref, double t0, double t1) {
  double m = 0;
  for (int i = 0; i < int(r("n_valid_time")); ++i) {
    const double t = r("hist_t", i);
    if (t >= t0 && t <= t1) m = std::max(m, std::fabs(r("hist_" + comp, i) - ref));
  }
  return m;
}

TEST(TslipResponse, FixedVppTrunkStillOscillatesAfter15s) {
  for (auto [xd, phi] : {std::pair{1.0, 90.0}, std::pair{0.0, 70.0}}) {
    PointResult r = Response(10, 0.5, 0.08, xd, phi, 0, 0);
    ASSERT_TRUE(r.status.ok()) << r.status.message;
    EXPECT_EQ(r("n_valid_apex"), 41);
    EXPECT_EQ(r("n_valid_time"), r.f.at("hist_t").size());
    const double late = MaxDev(r, "phi", 90 * kDeg, 14, 16);
    EXPECT_GT(late, 0.2 * kDeg) << "xdot0 " << xd << " phi0 " << phi;
    EXPECT_LT(late, 5 * kDeg);
    // The time history passes through the apex states (apex markers on the curves).
    // The trunk turns at constant rate in flight, so linear interpolation is exact there.
    const double dt = r("hist_t", 1);
    for (int k = 1; k < 10; ++k) {
      const double ta = r("apex_t", k);
      const int i = int(std::floor(ta / dt));
      const double a = ta / dt - i;
      EXPECT_NEAR((1 - a) * r("hist_phi", i) + a * r("hist_phi", i + 1), r("apex_phi", k), 1e-9);
    }
  }
}

TEST(TslipResponse, DeadBeatSettlesInUnder3sWithTheFinalFixedPointEstimate) {
  PointResult with = Response(20, 0.5, 0.01, 1.0, 70, 1, 1);
  PointResult without = Response(20, 0.5, 0.01, 1.0, 70, 1, 0);
  ASSERT_TRUE(with.status.ok() && without.status.ok());
  // With eq. 13: the disturbance is gone after 3 s (within 5 % of the 20 deg and of 1 m/s).
  EXPECT_LT(MaxDev(with, "phi", 90 * kDeg, 3.5, 20), 1 * kDeg);
  EXPECT_LT(MaxDev(with, "xdot", 0, 3.5, 20), 0.05);
  // Without it, a lightly damped oscillation remains long after 3 s.
  EXPECT_GT(MaxDev(without, "xdot", 0, 8, 12), 0.005);
  EXPECT_GT(MaxDev(without, "xdot", 0, 8, 12), 10 * MaxDev(with, "xdot", 0, 8, 12));
}

TEST(TslipResponse, LqrOvershootsLessThanDeadBeat) {
  PointResult db = Response(20, 0.5, 0.01, 1.0, 70, 1, 1);
  PointResult lq = Response(20, 0.5, 0.01, 1.0, 70, 2, 1);
  ASSERT_TRUE(db.status.ok() && lq.status.ok());
  // Overshoot: the trunk angle above 90 deg after starting at 70 deg.
  double ov_db = 0, ov_lq = 0;
  for (int k = 0; k < 40; ++k) {
    ov_db = std::max(ov_db, db("apex_phi", k) - 90 * kDeg);
    ov_lq = std::max(ov_lq, lq("apex_phi", k) - 90 * kDeg);
  }
  EXPECT_LT(ov_lq, ov_db);
}

PointResult Robustness(double k_tilde, double mu, double r_vpp, int comp, double controller,
                       double gamma_max = 0.0) {
  const bool phi = comp == 1;
  return RunPoint("robustness", "tslip", {{"k_tilde", k_tilde}, {"mu", mu}, {"r_vpp", r_vpp}},
                  {{"y", 1.125},
                   {"phi", 90 * kDeg},
                   {"xdot", 0},
                   {"phidot", 0},
                   {"perturb", comp},
                   {"criterion", phi ? 1.0 : 0.0},
                   {"direction", phi ? -1.0 : 1.0},
                   {"delta_start", phi ? 5 * kDeg : 0.5},
                   {"delta_cap", phi ? 90 * kDeg : 10.0},
                   {"resolution", phi ? 0.1 * kDeg : 0.01},
                   {"controller", controller},
                   {"estimate_final", 1},
                   {"gamma_max", gamma_max}},
                  1e-8);
}

TEST(TslipRobustness, DeadBeatRecoversFrom8MetresPerSecond) {
  PointResult r = Robustness(20, 0.44, 0.01, 2, 1);
  ASSERT_TRUE(r.status.ok());
  EXPECT_GE(r("delta_max"), 8.0);
  EXPECT_LT(r("bracket_hi") - r("bracket_lo"), 0.01 + 1e-12);
}

// Paper: dead-beat with mu = 0.44, r_VPP = 0.01 m stabilises dphi0 = 90 deg. Reproduced only
// when the VPP angle is kept within +-90 deg of the trunk axis (the VPP stays on the CoM's
// upper side); without a limit the first dead-beat gamma exceeds 90 deg beyond ~60 deg of
// perturbation and the trunk tumbles (docs/reproduction/tslip.md).
TEST(TslipRobustness, DeadBeatWithVppAboveTheCoMRecoversFrom90Degrees) {
  PointResult lim = Robustness(20, 0.44, 0.01, 1, 1, 90 * kDeg);
  ASSERT_TRUE(lim.status.ok());
  EXPECT_EQ(lim("capped"), 1);  // 90 deg (the cap) tolerated
  PointResult free = Robustness(20, 0.44, 0.01, 1, 1);
  ASSERT_TRUE(free.status.ok());
  EXPECT_LT(free("delta_max"), 90 * kDeg);
}

// The bisection's answer against direct runs through the `response` analysis: just inside
// the limit the criterion holds, just outside it does not.
TEST(TslipRobustness, LimitAgreesWithDirectRuns) {
  PointResult r = Robustness(10, 0.5, 0.08, 2, 0);
  ASSERT_TRUE(r.status.ok());
  const double d = r("delta_max");
  EXPECT_GT(d, 0.2);
  auto final_ok = [](double xd0) {
    PointResult q = RunPoint(
        "response", "tslip", {{"k_tilde", 10}, {"mu", 0.5}, {"r_vpp", 0.08}},
        {{"y", 1.125}, {"phi", 90 * kDeg}, {"xdot", xd0}, {"phidot", 0}, {"n_apex", 50}}, 1e-8);
    if (!q.status.ok() || q("n_valid_apex") < 51) return false;
    for (int k = 48; k <= 50; ++k)
      if (std::fabs(q("apex_xdot", k)) >= 0.05) return false;
    return true;
  };
  EXPECT_TRUE(final_ok(d));
  EXPECT_FALSE(final_ok(r("bracket_hi")));
}

TEST(TslipVppControl, ClosedLoopEigenvalues) {
  PointResult r = RunPoint("vpp_control", "tslip", {{"k_tilde", 20}, {"mu", 0.5}, {"r_vpp", 0.01}},
                           {{"y", 1.125}, {"phi", 70 * kDeg}, {"xdot", 1}, {"phidot", 0}});
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  EXPECT_EQ(r("ctrb_rank"), 3);
  EXPECT_NEAR(r("b_y"), 0.0, 1e-6);  // eq. 7: gamma does not move the height to first order
  // Dead-beat: a nilpotent 3x3 has eigenvalues ~ eps^(1/3) in floating point.
  EXPECT_LT(r("cl_deadbeat_nominal_lmax"), 1e-3);
  EXPECT_LT(r("cl_deadbeat_final_with_lmax"), 1e-3);
  // The nominal gain at the final height leaves a slow mode (the lightly damped oscillation).
  EXPECT_GT(r("cl_deadbeat_final_without_lmax"), 0.3);
  // eq. 13 from the perturbed apex.
  const double yf = 1.125 + (1.0 + 4.58 / 80 * 0) / (2 * 9.81);
  EXPECT_NEAR(r("y_f"), yf, 1e-12);
  EXPECT_LT(r("riccati_residual"), 1e-8);
}

}  // namespace
}  // namespace hopstab
