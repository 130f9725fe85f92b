// The TSLIP VPP controllers through the general closed-loop analyses `recovery` and
// `convergence` (controller registry + control::RunClosedLoop), against the paper and physical
// arguments (Sharbafi et al., sec. II-D-2 and III-B):
// - dead-beat places the three eigenvalues of A - B K at 0, so the linearised error vanishes
//   after n = 3 steps; the model is mirror-symmetric (phi -> pi - phi, xdot, phidot, gamma ->
//   their negatives, y unchanged), so the map of X = [dphi, xdot, phidot] is odd and has no
//   quadratic terms: the residual at apex 3 after a small trunk push is third order (doubling
//   the push multiplies it by 8), while the height, an even function, moves at second order;
// - VPPC-DB with the eq. 13 estimate rejects the Fig. 5 perturbation [1 m/s, 20 deg] in less
//   than 3 s, VPPC-FP (no event-based control, lambda_max = 0.865) needs about 15 s;
// - dead-beat is the minimum-step law of the linearised map, so LQR never needs fewer steps;
// - in `convergence`, the input at every apex is the law gamma_k = -K X_k with the gain K that
//   the `vpp_control` analysis designs at the eq. 13 final fixed point.
// The height is neutral and not controllable by gamma (eqs. 7-8), so the recovery criterion
// ignores it (check_y = 0).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "../support/run_point.hpp"

namespace hopstab {
namespace {
using test_support::PointResult;
using test_support::RunPoint;
constexpr double kDeg = 3.14159265358979323846 / 180;
constexpr double kDeadBeat = 1, kLqr = 2, kNone = 0, kState = 1;

const std::map<std::string, double> kFig5Model = {{"k_tilde", 20}, {"mu", 0.5}, {"r_vpp", 0.01}};
const std::map<std::string, double> kFig4Model = {{"k_tilde", 10}, {"mu", 0.5}, {"r_vpp", 0.08}};

PointResult Recovery(const std::map<std::string, double>& model, double controller, double dphi_deg,
                     double dxdot, int n_steps, std::map<std::string, double> extra = {}) {
  std::map<std::string, double> a = {
      {"y", 1.125},           {"phi", 90 * kDeg},         {"xdot", 0},
      {"phidot", 0},          {"perturbation", kState},   {"offset_phi", -dphi_deg * kDeg},
      {"offset_xdot", dxdot}, {"controller", controller}, {"estimate_final", 1},
      {"check_y", 0},         {"n_steps", n_steps}};
  for (const auto& [k, v] : extra) a[k] = v;
  return RunPoint("recovery", "tslip", model, a);
}

TEST(TslipLoop, DeadBeatRejectsASmallTrunkPushInThreeStepsWithAThirdOrderResidual) {
  const PointResult p1 = Recovery(kFig5Model, kDeadBeat, 1.0, 0.0, 6);
  const PointResult p2 = Recovery(kFig5Model, kDeadBeat, 2.0, 0.0, 6);
  ASSERT_TRUE(p1.status.ok()) << p1.status.message;
  ASSERT_TRUE(p2.status.ok()) << p2.status.message;
  // Within 1 % (0.01 rad, m/s, rad/s) from the dead-beat horizon n = 3 on.
  EXPECT_EQ(p1("recovered"), 1);
  EXPECT_LE(p1("steps_to_recover"), 3);
  EXPECT_LE(p2("steps_to_recover"), 3);
  // The residual at apex 3 is third order in the push (odd map): doubling the push multiplies
  // it by 2^3 (6.5..9 allows for the fifth-order term), while the initial error only doubles.
  EXPECT_NEAR(p2("error", 0) / p1("error", 0), 2.0, 1e-9);
  const double ratio = p2("error", 3) / p1("error", 3);
  EXPECT_GT(ratio, 6.5);
  EXPECT_LT(ratio, 9.0);
  EXPECT_LT(p1("error", 3), 0.05 * p1("error", 0));
  // The height (not checked) moves at second order: doubling the push multiplies it by 4.
  EXPECT_NEAR(p2("pe_y", 6) / p1("pe_y", 6), 4.0, 0.3);
  EXPECT_LT(p1("pe_y", 6), 0.01);
}

// Seconds to within 5 % of a 20 deg trunk push (1 deg; and 0.05 m/s, 0.05 rad/s): the steps
// from `recovery`, the time of that apex from a `response` run of the same controller.
double SecondsToReject(double controller, const std::map<std::string, double>& model, double dxdot,
                       int cap) {
  const std::map<std::string, double> crit = {
      {"tolerance", 5}, {"scale_phi", 20 * kDeg}, {"scale_xdot", 1}, {"scale_phidot", 1}};
  const PointResult r = Recovery(model, controller, 20, dxdot, cap, crit);
  EXPECT_TRUE(r.status.ok()) << r.status.message;
  if (r("recovered") != 1) return std::numeric_limits<double>::infinity();
  const PointResult t = RunPoint("response", "tslip", model,
                                 {{"y", 1.125},
                                  {"phi", 70 * kDeg},
                                  {"xdot", dxdot},
                                  {"phidot", 0},
                                  {"n_apex", cap},
                                  {"controller", controller},
                                  {"estimate_final", 1}});
  EXPECT_TRUE(t.status.ok());
  return t("apex_t", size_t(r("steps_to_recover")));
}

TEST(TslipLoop, DeadBeatRejectsTheFig5PerturbationInUnder3sAndFixedVppNeedsMuchLonger) {
  // Fig. 5: [xdot0, dphi0] = [1 m/s, 20 deg], VPPC-DB with the estimate: "less than 3 s".
  EXPECT_LT(SecondsToReject(kDeadBeat, kFig5Model, 1.0, 30), 3.0);
  // Fig. 4: phi0 = 70 deg, VPPC-FP at [10, 0.5, 0.08]: "15 s which was required for VPPC-FP".
  EXPECT_GT(SecondsToReject(kNone, kFig4Model, 0.0, 60), 10.0);
}

TEST(TslipLoop, LqrRecoversButNeverFasterThanDeadBeat) {
  for (auto [dphi, dxdot] : {std::pair{5.0, 0.0}, std::pair{20.0, 1.0}}) {
    const PointResult db = Recovery(kFig5Model, kDeadBeat, dphi, dxdot, 30);
    const PointResult lq = Recovery(kFig5Model, kLqr, dphi, dxdot, 30);
    ASSERT_TRUE(db.status.ok() && lq.status.ok());
    ASSERT_EQ(db("recovered"), 1);
    ASSERT_EQ(lq("recovered"), 1) << dphi;
    EXPECT_GE(lq("steps_to_recover"), db("steps_to_recover")) << dphi;
  }
}

TEST(TslipLoop, ConvergenceAppliesTheVppLawWithTheGainOfVppControl) {
  const std::map<std::string, double> s0 = {
      {"y", 1.125}, {"phi", 70 * kDeg}, {"xdot", 1}, {"phidot", 0}};
  std::map<std::string, double> a = s0;
  a["controller"] = kDeadBeat;
  a["estimate_final"] = 1;
  a["n_steps"] = 8;
  const PointResult c = RunPoint("convergence", "tslip", kFig5Model, a);
  ASSERT_TRUE(c.status.ok()) << c.status.message;
  EXPECT_EQ(c("n_valid"), 9);
  const PointResult g = RunPoint("vpp_control", "tslip", kFig5Model, s0);
  ASSERT_TRUE(g.status.ok()) << g.status.message;
  for (int k = 0; k < 8; ++k) {
    // gamma_k = -K_f X_k, X_k = [phi - 90 deg, xdot, phidot] (the fixed point S_f* is symmetric).
    const double gamma = -(g("k_deadbeat_final", 0) * (c("apex_phi", k) - 90 * kDeg) +
                           g("k_deadbeat_final", 1) * c("apex_xdot", k) +
                           g("k_deadbeat_final", 2) * c("apex_phidot", k));
    EXPECT_NEAR(c("input_gamma", k), gamma, 1e-6 * (1 + std::fabs(gamma))) << k;
    // A gain law: no objective, no evaluations, no desired apex.
    EXPECT_TRUE(std::isnan(c("J_predicted", k)));
    EXPECT_EQ(c("evaluations", k), 0);
    EXPECT_TRUE(std::isnan(c("desired_phi", k)));
  }
  // The trunk is upright and the hopping in place at the end.
  EXPECT_NEAR(c("error_phi", 8), 20 * kDeg, 0.5 * kDeg);  // target = initial: s0
  EXPECT_LT(std::fabs(c("apex_xdot", 8)), 0.01);
}

}  // namespace
}  // namespace hopstab
