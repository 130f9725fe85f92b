// Ground contact against hand-solved cases: a block on a slope (stick below the friction
// angle, slide above it with g (sin a - mu cos a), stop where v0^2 / (2 a) says), the leg held
// statically on the ground with a chosen force, and the plastic impact of eq. (11) against an
// independent KKT solve.
#include "packages/sea_leg/contact.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "packages/sea_leg/system.hpp"

namespace hopstab::sea_leg {
namespace {

// A block as q = [x along the slope, y normal to it, rotation]: contact directions are the
// slope's normal (y) and tangent (x), gravity tilted by the slope angle.
struct Block {
  double m = 2.0, g = 9.81, alpha = 0.0;
  Mat3 M() const { return Eigen::Vector3d(m, m, 0.1).asDiagonal(); }
  Vec3 F() const { return {-m * g * std::sin(alpha), -m * g * std::cos(alpha), 0.0}; }
  ContactKinematics K(double xd) const {
    ContactKinematics k;
    k.W << 0, 1, 1, 0, 0, 0;  // w_N = e_y, w_T = e_x
    k.bias.setZero();
    k.foot = Vec2::Zero();
    k.foot_vel = Vec2(xd, 0.0);
    return k;
  }
};

TEST(SeaLegContact, BlockSticksBelowTheFrictionAngleAndSlidesAbove) {
  const double mu = 0.5;  // friction angle atan(0.5) = 26.57 deg
  for (double deg : {10.0, 20.0, 26.0, 27.0, 35.0}) {
    Block b;
    b.alpha = deg * M_PI / 180.0;
    const StickSolution st = SolveStick(b.M(), b.F(), b.K(0.0));
    EXPECT_NEAR(st.lambda[0], b.m * b.g * std::cos(b.alpha), 1e-12);
    EXPECT_NEAR(st.lambda[1], b.m * b.g * std::sin(b.alpha), 1e-12);
    const bool sticks = std::fabs(st.lambda[1]) <= mu * st.lambda[0];
    EXPECT_EQ(sticks, std::tan(b.alpha) <= mu) << deg;
    if (!sticks) {
      // Sliding down the slope (s = -1): friction +mu N up the slope.
      const SlipSolution sl = SolveSlip(b.M(), b.F(), b.K(-1e-3), -1, mu);
      EXPECT_NEAR(sl.qdd[0], -b.g * (std::sin(b.alpha) - mu * std::cos(b.alpha)), 1e-12);
      EXPECT_NEAR(sl.lambda_n, b.m * b.g * std::cos(b.alpha), 1e-12);
      EXPECT_NEAR(sl.qdd[1], 0.0, 1e-12);
    }
  }
}

// The sliding block in the engine: slip domain with the slip-stop guard of SeaLegSystem's
// kind (foot velocity rising through 0 while sliding -x).
struct SlidingBlock {
  static constexpr int kDim = 2;
  using State = std::array<double, 2>;  // x, x'
  Block b;
  double mu = 0.5;
  void Flow(int, double, const State& x, State& d) const {
    d[0] = x[1];
    d[1] = SolveSlip(b.M(), b.F(), b.K(x[1]), -1, mu).qdd[0];
  }
  int NumGuards(int) const { return 1; }
  hybrid::GuardDirection Direction(int, int) const { return hybrid::GuardDirection::kRising; }
  double GuardValue(int, int, double, const State& x) const { return x[1]; }
  hybrid::Jump OnGuard(int, int, double, State&) const {
    return hybrid::Jump::Stop(Outcome::kSectionReached);
  }
};

TEST(SeaLegContact, SlidingBlockStopsAtTheAnalyticDistance) {
  SlidingBlock s;
  s.b.alpha = 15.0 * M_PI / 180.0;
  const double v0 = 1.7;
  const double a = s.b.g * (s.mu * std::cos(s.b.alpha) - std::sin(s.b.alpha));
  hybrid::IntegratorOptions o;
  const auto r = hybrid::Simulate(s, 0, 0.0, {0.0, -v0}, o);
  ASSERT_EQ(r.outcome, Outcome::kSectionReached);
  EXPECT_NEAR(r.t, v0 / a, 1e-10);
  EXPECT_NEAR(r.x[0], -v0 * v0 / (2 * a), 1e-10);
}

// The leg at rest on the ground, its springs deflected so that it is in static equilibrium
// with a chosen ground force [Mtot g, lambda_T]. Everything here is written out by hand, not
// taken from dynamics.cpp.
State StaticLeg(const SeaLegParams& p, double lambda_t) {
  const double y = 0.33, a = 0.5, b = 1.1;
  const double mt = p.m_b + p.m_t + p.m_s;
  const Vec3 qg = -p.g * Vec3(mt,
                              p.m_t * p.c_t * std::sin(a) +
                                  p.m_s * (p.l_t * std::sin(a) + p.c_s * std::sin(a - b)),
                              -p.m_s * p.c_s * std::sin(a - b));
  const Vec3 wn(1, p.l_t * std::sin(a) + p.l_s * std::sin(a - b), -p.l_s * std::sin(a - b));
  const Vec3 wt(0, p.l_t * std::cos(a) + p.l_s * std::cos(a - b), -p.l_s * std::cos(a - b));
  const Vec3 gen = qg + wn * (mt * p.g) + wt * lambda_t;  // must be cancelled by the springs
  const double tau_h = gen[1], tau_k = gen[2];
  // Knee: c d + P tanh(d / d0) = tau_k, by bisection.
  double lo = -3, hi = 3;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (p.knee_c * mid + p.knee_preload * std::tanh(mid / p.knee_delta0) < tau_k ? lo : hi) = mid;
  }
  State x{};
  x[kY] = y;
  x[kGh] = a;
  x[kGk] = b;
  x[kPhiH] = a - tau_h / p.hip_c;
  x[kPhiK] = b - 0.5 * (lo + hi);
  return x;
}

TEST(SeaLegContact, StaticLegStickForcesAreTheHandSolvedOnes) {
  SeaLegParams p;
  const double mt = p.m_b + p.m_t + p.m_s;
  const double lt = 0.5 * mt * p.g;  // lambda_T / lambda_N = 0.5
  const State x = StaticLeg(p, lt);
  SeaLeg leg(p);
  RunContext ctx;
  SeaLegSystem sys(leg, &ctx);
  const Vec2 lam = sys.ContactForce(kStick, x);
  EXPECT_NEAR(lam[0], mt * p.g, 1e-9);
  EXPECT_NEAR(lam[1], lt, 1e-9);
  State dx{};
  sys.Flow(kStick, 0.0, x, dx);
  for (int i = kYd; i <= kGkd; ++i) EXPECT_NEAR(dx[i], 0.0, 1e-9) << i;
}

TEST(SeaLegContact, FrictionConeDecidesStickOrSlipOfTheStaticLeg) {
  SeaLegParams p;
  const double mt = p.m_b + p.m_t + p.m_s;
  for (double ratio : {-0.7, -0.3, 0.3, 0.7}) {
    for (double mu : {0.5}) {
      p.mu = mu;
      SeaLeg leg(p);
      RunContext ctx;
      SeaLegSystem sys(leg, &ctx);
      const State x = StaticLeg(p, ratio * mt * p.g);
      const int d = sys.ChooseGroundDomain(x);
      if (std::fabs(ratio) <= mu) {
        EXPECT_EQ(d, kStick) << ratio;
        continue;
      }
      // The ground would have to push +x (ratio > 0) to hold the foot: it slides to -x.
      EXPECT_EQ(d, ratio > 0 ? kSlipNeg : kSlipPos) << ratio;
      const Vec2 lam = sys.ContactForce(d, x);
      EXPECT_NEAR(lam[1], (ratio > 0 ? 1 : -1) * mu * lam[0], 1e-12);
      // ... and the foot does accelerate that way.
      State dx{};
      sys.Flow(d, 0.0, x, dx);
      const ContactKinematics k = leg.Contact(SeaLeg::Q(x), SeaLeg::Qd(x));
      const double xdd = k.W.col(1).dot(Vec3(dx[kYd], dx[kGhd], dx[kGkd])) + k.bias[1];
      EXPECT_LT(ratio > 0 ? xdd : -xdd, 0.0) << ratio;
      const double ydd = k.W.col(0).dot(Vec3(dx[kYd], dx[kGhd], dx[kGkd])) + k.bias[0];
      EXPECT_NEAR(ydd, 0.0, 1e-9);
    }
  }
}

// Eq. (11) against the KKT form of a plastic impact: q'+ minimises the kinetic energy of the
// velocity change subject to W^T q'+ = 0, i.e. [M W; W^T 0] [q'+; -Lambda] = [M q'-; 0].
TEST(SeaLegContact, PlasticImpactMatchesTheKktSolveAndConservesFreeMomentum) {
  SeaLegParams p;
  SeaLeg leg(p);
  const Vec3 q(0.33, 0.45, 1.0), qdm(-1.4, 1.2, -0.8);
  const Mat3 M = leg.Mass(q);
  const ContactKinematics k = leg.Contact(q, qdm);
  Eigen::Matrix<double, 5, 5> A = Eigen::Matrix<double, 5, 5>::Zero();
  A.topLeftCorner<3, 3>() = M;
  A.topRightCorner<3, 2>() = k.W;
  A.bottomLeftCorner<2, 3>() = k.W.transpose();
  Eigen::Matrix<double, 5, 1> rhs = Eigen::Matrix<double, 5, 1>::Zero();
  rhs.head<3>() = M * qdm;
  const Eigen::Matrix<double, 5, 1> sol = A.fullPivLu().solve(rhs);
  const ImpactSolution im = SolveImpact(M, k, qdm, 10.0);  // wide cone: sticking impact
  ASSERT_FALSE(im.sliding);
  EXPECT_NEAR(im.lambda_stick[0], -sol[3], 1e-10);
  EXPECT_NEAR(im.lambda_stick[1], -sol[4], 1e-10);
  EXPECT_NEAR((im.qd_plus - sol.head<3>()).norm(), 0.0, 1e-10);
  // Foot at rest after; momentum along ker W^T unchanged; loss = KE of the velocity change.
  EXPECT_NEAR((k.W.transpose() * im.qd_plus).norm(), 0.0, 1e-12);
  const Vec3 u = k.W.col(0).cross(k.W.col(1));  // spans ker W^T
  EXPECT_NEAR(u.dot(M * im.qd_plus), u.dot(M * qdm), 1e-10);
  const Vec3 dq = im.qd_plus - qdm;
  const double loss = 0.5 * qdm.dot(M * qdm) - 0.5 * im.qd_plus.dot(M * im.qd_plus);
  EXPECT_NEAR(loss, 0.5 * dq.dot(M * dq), 1e-10);
}

TEST(SeaLegContact, SlidingImpactStaysOnTheConeAndSlides) {
  SeaLegParams p;
  SeaLeg leg(p);
  const Vec3 q(0.33, 0.45, 1.0), qdm(-1.4, 1.2, -0.8);
  const Mat3 M = leg.Mass(q);
  const ContactKinematics k = leg.Contact(q, qdm);
  const ImpactSolution stick = SolveImpact(M, k, qdm, 10.0);
  const double mu = 0.5 * std::fabs(stick.lambda_stick[1] / stick.lambda_stick[0]);
  const ImpactSolution im = SolveImpact(M, k, qdm, mu);
  ASSERT_TRUE(im.sliding);
  EXPECT_NEAR(std::fabs(im.lambda[1]), mu * im.lambda[0], 1e-12);
  EXPECT_GT(im.lambda[0], 0.0);
  const Vec2 v = k.W.transpose() * im.qd_plus;  // [normal, tangential] foot velocity
  EXPECT_NEAR(v[0], 0.0, 1e-12);
  EXPECT_GT(v[1] * im.slip_sign, 0.0);  // slides the way friction opposes
  EXPECT_LT(im.lambda[1] * v[1], 0.0);
  EXPECT_GT(0.5 * qdm.dot(M * qdm), 0.5 * im.qd_plus.dot(M * im.qd_plus));  // dissipative
}

TEST(SeaLegContact, RotorVelocitiesDoNotJumpAtImpact) {
  SeaLegParams p;
  SeaLeg leg(p);
  RunContext ctx;
  ctx.sampling = false;
  SeaLegSystem sys(leg, &ctx);
  State x{};
  x[kGh] = 0.45;
  x[kGk] = 1.0;
  x[kY] = leg.FootBelowHip(0.45, 1.0);
  x[kYd] = -1.4;
  x[kGhd] = 1.2;
  x[kGkd] = -0.8;
  x[kPhiH] = 0.4;
  x[kOmH] = 1.1;
  x[kPhiK] = 1.0;
  x[kOmK] = -0.9;
  const State before = x;
  const int g = 0;  // touch-down is flight guard 0
  ASSERT_EQ(sys.Kind(kFlight, g), SeaLegSystem::kTouchDown);
  sys.OnGuard(kFlight, g, 0.0, x);
  for (int i : {kY, kGh, kGk, kPhiH, kOmH, kPhiK, kOmK}) EXPECT_EQ(x[i], before[i]) << i;
  EXPECT_NE(x[kYd], before[kYd]);
}

}  // namespace
}  // namespace hopstab::sea_leg
