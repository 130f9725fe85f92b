// The controller's pieces against independent calculations: eq. (4) as a contraction, eq. (5)'s
// hip profile keeping the predicted foot vertical, the speed-matching rates giving a zero
// tangential impulse in an independent eq. (11) solve; and the closed loop: the 2-phase
// adaptation removes the slip within about three iterations (sec. III, Fig. 5).
#include "packages/sea_leg/controller.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "packages/sea_leg/hop.hpp"

namespace hopstab::sea_leg {
namespace {

// Eq. (4) on a linear plant: the measured deflection is delta'(i) = a(i) + b delta_hat(i)
// (the leg's response depends linearly on the estimate through the hip command). The fixed
// point is a / (1 - b); the error shrinks by |1 - k + k b| per iteration, < 1 for 0 < k < 1
// and |b| < 1.
TEST(SeaLegController, AdaptiveUpdateIsAContractionForKBetweenZeroAndOne) {
  const double a = 0.2, b = -0.3, fixed = a / (1 - b);
  for (double k : {0.1, 0.3, 0.6, 0.9}) {
    double est = 0.0, err_prev = std::fabs(est - fixed);
    const double err0 = err_prev;
    for (int it = 0; it < 20; ++it) {
      const double meas = a + b * est;
      est = (1 - k) * est + k * meas;  // eq. (4), the controller's formula below
      const double err = std::fabs(est - fixed);
      EXPECT_NEAR(err, std::fabs(1 - k + k * b) * err_prev, 1e-12);
      err_prev = err;
    }
    EXPECT_NEAR(err_prev, std::pow(std::fabs(1 - k + k * b), 20) * err0, 1e-12) << k;
  }
}

// The controller's Adapt() applies exactly eq. (4) pointwise to its profile.
TEST(SeaLegController, AdaptAppliesEquationFourToTheMeasuredProfile) {
  SeaLegParams p;
  p.delay = 0.0;
  SeaLeg leg(p);
  ControllerParams c;
  c.profile_samples = 8;
  c.update_k = 0.25;
  c.phi_k_takeoff = 0.99;  // stance ends after a few samples of knee thrust
  Estimates e0 = Estimates::Zero(8);
  for (int i = 0; i < 8; ++i) e0.hip[i] = 0.01 * i, e0.knee[i] = -0.02 * i;
  HoppingController ctrl(leg, c, e0);
  ctrl.BeginJump();
  Sensors s;
  s.y = 1.0;
  s.phi = {c.gamma_h_flight, c.gamma_k_flight};
  s.delta = {0.0, 0.0};  // arms eq. (12)
  ctrl.Sample(s);
  std::vector<double> dh, dk;
  for (int j = 0; j < 6; ++j) {
    s.t += p.sample_time;
    s.delta = {0.01 + 0.001 * j, 0.1 + 0.01 * j};  // loaded: stance detected at j = 0
    s.phi[1] = c.gamma_k_flight - 0.05 * j;        // below phi_k_takeoff from j = 1
    dh.push_back(s.delta[0]);
    dk.push_back(s.delta[1]);
    ctrl.Sample(s);
  }
  const Estimates m = ctrl.Measurement();
  ASSERT_EQ(m.hip.size(), 8u);
  ctrl.Adapt();
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(ctrl.estimates().hip[i], 0.75 * e0.hip[i] + 0.25 * m.hip[i], 1e-15);
    EXPECT_NEAR(ctrl.estimates().knee[i], 0.75 * e0.knee[i] + 0.25 * m.knee[i], 1e-15);
  }
  EXPECT_DOUBLE_EQ(m.hip[0], dh[0]);
  EXPECT_DOUBLE_EQ(m.knee[1], dk[1]);
}

// Eq. (5)-(6): along the predicted joint angles gamma_hat = phi + delta_hat the foot keeps its
// horizontal position (eq. 2 = 0), for a non-trivial estimate profile.
TEST(SeaLegController, StancePlanKeepsThePredictedFootVertical) {
  SeaLegParams p;
  SeaLeg leg(p);
  ControllerParams c;
  c.profile_samples = 120;
  Estimates e = Estimates::Zero(c.profile_samples);
  for (int i = 0; i < c.profile_samples; ++i) {
    const double t = i * p.sample_time;
    e.knee[i] = 0.4 * std::sin(M_PI * t / 0.2);
    e.hip[i] = -0.05 * std::sin(M_PI * t / 0.2);
  }
  const StancePlan plan = PlanStance(leg, c, e, 0.6, 1.2);
  auto foot_x = [&](int i) {
    const double gh = plan.phi_h[i] + e.hip[i], gk = plan.phi_k[i] + e.knee[i];
    return p.l_t * std::sin(gh) - p.l_s * std::sin(gk - gh);  // x_fp of eq. (2)
  };
  for (int i = 0; i < c.profile_samples; ++i) EXPECT_NEAR(foot_x(i), foot_x(0), 2e-7) << i;
  EXPECT_NEAR(plan.phi_k[10], 1.2 - c.omega_knee * 10 * p.sample_time, 1e-15);
}

// Speed matching: at the rates chosen, an independent plastic impact (KKT form of eq. 11)
// has zero tangential impulse, and the foot still moves down into the ground.
TEST(SeaLegController, SpeedMatchingRatesCancelTheTangentialImpulse) {
  SeaLegParams p;
  SeaLeg leg(p);
  for (double gk : {0.9, 1.2, 1.5}) {
    const double gh = 0.5 * gk, yd = -1.3;
    const Vec2 u = SpeedMatchingRates(leg, gh, gk, yd);
    const Vec3 q(0.3, gh, gk), qd(yd, u[0], u[1]);
    const Mat3 M = leg.Mass(q);
    const ContactKinematics k = leg.Contact(q, qd);
    Eigen::Matrix<double, 5, 5> A = Eigen::Matrix<double, 5, 5>::Zero();
    A.topLeftCorner<3, 3>() = M;
    A.topRightCorner<3, 2>() = k.W;
    A.bottomLeftCorner<2, 3>() = k.W.transpose();
    Eigen::Matrix<double, 5, 1> rhs = Eigen::Matrix<double, 5, 1>::Zero();
    rhs.head<3>() = M * qd;
    const Eigen::Matrix<double, 5, 1> sol = A.fullPivLu().solve(rhs);
    EXPECT_NEAR(sol[4], 0.0, 1e-12) << gk;  // -Lambda_T
    EXPECT_LT(sol[3], 0.0) << gk;           // Lambda_N > 0
    EXPECT_LT(k.foot_vel[1], 0.0) << gk;
    // Smallest joint speeds: any other zero-impulse rate vector is faster.
    const Vec2 u2 = SpeedMatchingRates(leg, gh, gk, 2 * yd);
    EXPECT_NEAR((u2 - 2 * u).norm(), 0.0, 1e-12);  // linear in y'
  }
}

// Closed loop, 2-phase (no speed matching), damped hip (see configs/sea_leg.ini): the paper's
// claim "eliminated within three speed profile adaptation iterations" (Fig. 5) as a criterion,
// not a stored output: the slip of iteration 4 is below 0.1 mm and far below iteration 1's.
TEST(SeaLegController, TwoPhaseAdaptationRemovesTheSlip) {
  SeaLegParams p;
  p.hip_d = 1.0;
  SeaLeg leg(p);
  ControllerParams c;
  c.speed_matching = false;
  HoppingController ctrl(leg, c, Estimates::Zero(c.profile_samples));
  State x{};
  x[kGh] = x[kPhiH] = c.gamma_h_flight;
  x[kGk] = x[kPhiK] = c.gamma_k_flight;
  x[kY] = leg.FootBelowHip(c.gamma_h_flight, c.gamma_k_flight) + 0.1;
  hybrid::IntegratorOptions o;
  std::vector<double> slip;
  for (int j = 0; j < 5; ++j) {
    const HopResult r = SimulateHop(leg, x, &ctrl, o);
    ASSERT_TRUE(r.status.ok()) << r.status.message;
    slip.push_back(std::fabs(r.slip_distance));
    ctrl.Adapt();
    x = r.apex;
  }
  EXPECT_GT(slip[0], 1e-3);
  EXPECT_LT(slip[3], 1e-4);
  EXPECT_LT(slip[4], 1e-4);
}

}  // namespace
}  // namespace hopstab::sea_leg
