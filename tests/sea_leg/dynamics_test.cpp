// The leg's multibody dynamics against independent calculations: kinetic energy from finite
// differences of the segment positions, and the energy balance of a passive drop.
#include "packages/sea_leg/dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "packages/sea_leg/system.hpp"

namespace hopstab::sea_leg {
namespace {

// Segment centre positions written out independently of dynamics.cpp.
struct Points {
  Vec2 thigh, shank;
  double thigh_angle, shank_angle;
};
Points Positions(const SeaLegParams& p, const Vec3& q) {
  const double y = q[0], a = q[1], b = q[2];
  const Vec2 knee(p.l_t * std::sin(a), y - p.l_t * std::cos(a));
  // The shank points from the knee at the absolute angle a - b from the downward vertical.
  return {Vec2(p.c_t * std::sin(a), y - p.c_t * std::cos(a)),
          knee + p.c_s * Vec2(std::sin(a - b), -std::cos(a - b)), a, a - b};
}

TEST(SeaLegDynamics, MassMatrixGivesTheKineticEnergyOfTheSegments) {
  SeaLegParams p;
  SeaLeg leg(p);
  const Vec3 q(0.35, 0.4, 0.9), qd(-1.3, 2.1, -3.4);
  const double h = 1e-6;
  const Points a = Positions(p, q + h * qd), b = Positions(p, q - h * qd);
  const Vec2 vt = (a.thigh - b.thigh) / (2 * h), vs = (a.shank - b.shank) / (2 * h);
  const double wt = (a.thigh_angle - b.thigh_angle) / (2 * h);
  const double ws = (a.shank_angle - b.shank_angle) / (2 * h);
  const double T = 0.5 * p.m_b * qd[0] * qd[0] + 0.5 * p.m_t * vt.squaredNorm() +
                   0.5 * p.m_s * vs.squaredNorm() + 0.5 * p.i_t * wt * wt + 0.5 * p.i_s * ws * ws;
  EXPECT_NEAR(0.5 * qd.dot(leg.Mass(q) * qd), T, 1e-8 * T);
}

TEST(SeaLegDynamics, FootKinematicsMatchEquationTwo) {
  SeaLegParams p;
  SeaLeg leg(p);
  const Vec3 q(0.35, 0.4, 0.9), qd(-1.3, 2.1, -3.4);
  const ContactKinematics k = leg.Contact(q, qd);
  // eq. (2): x_fp' = l_T cos(gH) gH' - l_S cos(gK - gH) (gK' - gH')
  const double xd =
      p.l_t * std::cos(q[1]) * qd[1] - p.l_s * std::cos(q[2] - q[1]) * (qd[2] - qd[1]);
  EXPECT_NEAR(k.foot_vel[0], xd, 1e-14);
  // Foot acceleration bias by finite differences of the foot velocity along the motion.
  const double h = 1e-6;
  const ContactKinematics kp = leg.Contact(q + h * qd, qd), km = leg.Contact(q - h * qd, qd);
  EXPECT_NEAR(k.bias[0], (kp.foot_vel[1] - km.foot_vel[1]) / (2 * h), 1e-6);
  EXPECT_NEAR(k.bias[1], (kp.foot_vel[0] - km.foot_vel[0]) / (2 * h), 1e-6);
}

// A passive drop: motors holding their angle, released from rest above the ground, bouncing on
// the springs with friction; over the whole run E(t) - E(0) = W_motor - E_damp - E_fric -
// (impact losses). A wrong Coriolis, gravity or spring term breaks the balance.
double DropImbalance(SeaLegParams p, double t_end, int* touchdowns, int* slips) {
  p.track_energy = true;
  SeaLeg leg(p);
  RunContext ctx;
  ctx.sampling = false;
  ctx.t_stop = t_end;
  State x{};
  x[kY] = 0.5;
  x[kGh] = 0.45;
  x[kGk] = 1.1;
  x[kPhiH] = 0.5;  // springs pre-deflected so the leg swings in flight
  x[kPhiK] = 1.1;
  MotorCommand hold;
  hold.phi = {0.5, 1.1};
  ctx.Start(leg, 0.0, hold, x);
  SeaLegSystem sys(leg, &ctx);
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = 1e-10;
  const auto r = hybrid::Simulate(sys, kFlight, 0.0, x, o);
  EXPECT_EQ(r.outcome, Outcome::kSectionReached);
  *touchdowns = ctx.log.touchdowns;
  *slips = ctx.log.slip_phases;
  const double lhs = leg.Energy(r.x) - leg.Energy(x);
  const double rhs = r.x[kWMotor] - r.x[kEDamp] - r.x[kEFric] - ctx.log.impact_energy_loss;
  return std::fabs(lhs - rhs) / leg.Energy(x);
}

TEST(SeaLegDynamics, PassiveDropBalancesEnergy) {
  SeaLegParams p;
  int td = 0, slips = 0;
  EXPECT_LT(DropImbalance(p, 1.0, &td, &slips), 1e-7);
  EXPECT_GE(td, 1);
}

TEST(SeaLegDynamics, PassiveDropOnSlipperyGroundBalancesEnergy) {
  SeaLegParams p;
  p.mu = 0.1;
  int td = 0, slips = 0;
  EXPECT_LT(DropImbalance(p, 1.0, &td, &slips), 1e-7);
  EXPECT_GE(slips, 1);  // the friction term is exercised
}

TEST(SeaLegDynamics, UndampedFlightConservesEnergyAndMotorWork) {
  SeaLegParams p;
  p.hip_d = p.knee_d_loaded = p.knee_d_unloaded = 0.0;
  int td = 0, slips = 0;
  EXPECT_LT(DropImbalance(p, 0.15, &td, &slips), 1e-8);  // before touch-down
  EXPECT_EQ(td, 0);
}

}  // namespace
}  // namespace hopstab::sea_leg
