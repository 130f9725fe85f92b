// The closed forms of models/aslip_approx against independent integrations and their limits,
// and the approximate apex map against the numerical one.
#include "packages/aslip/aslip_approx.hpp"

#include <gtest/gtest.h>

#include <boost/numeric/odeint.hpp>
#include <cmath>

#include "packages/aslip/aslip.hpp"

namespace hopstab::models {
namespace {
using aslip_approx::AngleSegment;
using aslip_approx::LegSegment;
constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.81;
const double kW = std::sqrt(20 * kG);  // gamma = 20, l0 = 1

// Reference: u'' = (l'' + g) / l u (eq. (8)) with the exact l of a segment, integrated by
// odeint's Dormand-Prince at tight tolerance (independent of the closed form of u).
void IntegrateU(const LegSegment& leg, double u0, double ud0, double tau, double& u, double& ud) {
  namespace odeint = boost::numeric::odeint;
  using S = std::array<double, 2>;
  S x = {u0, ud0};
  auto rhs = [&](const S& q, S& d, double t) {
    d[0] = q[1];
    d[1] = q[0] * (leg.Ldd(t) + kG) / leg.L(t);
  };
  odeint::integrate_adaptive(odeint::make_controlled(1e-13, 1e-13, odeint::runge_kutta_dopri5<S>()),
                             rhs, x, 0.0, tau, 1e-4);
  u = x[0];
  ud = x[1];
}

// Leg-length closed form vs a direct integration of l'' = -w^2 (l - r0 - v t), from
// touch-down (A = 0, the case where the paper's a = (l - r)/cos(beta) is 0/0).
TEST(AslipApprox, LegSegmentIsExactFromTouchDown) {
  namespace odeint = boost::numeric::odeint;
  for (double v : {-0.5, 0.0, 0.5}) {
    const LegSegment leg = LegSegment::From(1.0, -1.2, 1.0, v, kW);
    EXPECT_EQ(leg.A, 0.0);
    using S = std::array<double, 2>;
    S x = {1.0, -1.2};
    auto rhs = [&](const S& q, S& d, double t) {
      d[0] = q[1];
      d[1] = -kW * kW * (q[0] - 1.0 - v * t);
    };
    odeint::integrate_adaptive(
        odeint::make_controlled(1e-13, 1e-13, odeint::runge_kutta_dopri5<S>()), rhs, x, 0.0, 0.2,
        1e-4);
    EXPECT_NEAR(leg.L(0.2), x[0], 1e-10);
    EXPECT_NEAR(leg.Ld(0.2), x[1], 1e-9);
    // The bottom: l' = 0 rising, found analytically.
    const double tb = leg.FirstLdZero(true);
    ASSERT_GT(tb, 0.0);
    EXPECT_NEAR(leg.Ld(tb), 0.0, 1e-12);
    EXPECT_GT(leg.Ldd(tb), 0.0);
    for (double t = 0.001; t < tb; t += 0.001) EXPECT_LT(leg.Ld(t), 0.0);
  }
}

// The first-order Mathieu expansion u0 + eps u1 has an O(eps^2) error, the zeroth order u0
// an O(eps) error: halving the oscillation amplitude divides them by ~4 and ~2.
TEST(AslipApprox, AngleExpansionErrorIsSecondOrderInEps) {
  auto errors = [](double amp, double& e0, double& e1) {
    const LegSegment leg = LegSegment::From(1.0, -amp * kW, 1.0, 0.0, kW);  // a = amp
    const double u0 = 0.2, ud0 = -1.5, tau = 0.25;
    double u, ud, ur, udr;
    IntegrateU(leg, u0, ud0, tau, ur, udr);
    AngleSegment(leg, u0, ud0, 1.0, kG, false).Eval(tau, u, ud);
    e0 = std::fabs(u - ur);
    AngleSegment(leg, u0, ud0, 1.0, kG, true).Eval(tau, u, ud);
    e1 = std::fabs(u - ur);
  };
  double a0, a1, b0, b1;
  errors(0.04, a0, a1);
  errors(0.02, b0, b1);
  EXPECT_LT(a1, a0);
  EXPECT_GT(a0 / b0, 1.6);
  EXPECT_LT(a0 / b0, 2.4);
  EXPECT_GT(a1 / b1, 3.2);
  EXPECT_LT(a1 / b1, 4.8);
}

// u' of the closed form is the derivative of u (central difference).
TEST(AslipApprox, AngleDerivativeIsConsistent) {
  const LegSegment leg = LegSegment::From(0.97, 0.3, 1.02, 0.5, kW);
  const AngleSegment ang(leg, 0.1, -1.0, 1.05, kG);
  const double h = 1e-6;
  for (double t : {0.0, 0.05, 0.1, 0.2}) {
    double up, um, u, ud, tmp;
    ang.Eval(t + h, up, tmp);
    ang.Eval(t - h, um, tmp);
    ang.Eval(t, u, ud);
    EXPECT_NEAR(ud, (up - um) / (2 * h), 1e-7);
  }
  double u, ud;
  ang.Eval(0.0, u, ud);
  EXPECT_NEAR(u, 0.1, 1e-15);
  EXPECT_NEAR(ud, -1.0, 1e-14);
}

// The linear angle solution (eq. (8) on the exact leg) against odeint's Dormand-Prince on the
// same equation, for transition (v != 0) and settled segments; RK4 + Hermite converge at 4th
// order in the steps (halving h divides the error by ~16).
TEST(AslipApprox, LinearAngleMatchesAnIndependentIntegration) {
  using aslip_approx::AngleOrder;
  for (double v : {-0.5, 0.0, 0.5}) {
    const LegSegment leg = LegSegment::From(0.97, -1.1, 1.0, v, kW);
    const double u0 = 0.15, ud0 = -1.3, tau_end = 0.22;
    const AngleSegment ang(leg, u0, ud0, 1.0, kG, AngleOrder::kLinear, tau_end, 16);
    for (double t : {0.0, 0.013, 0.1, 0.17, 0.22}) {
      double u, ud, ur, udr;
      ang.Eval(t, u, ud);
      if (t > 0)
        IntegrateU(leg, u0, ud0, t, ur, udr);
      else
        ur = u0, udr = ud0;
      EXPECT_NEAR(u, ur, 2e-7) << v << " " << t;
      EXPECT_NEAR(ud, udr, 2e-6) << v << " " << t;
    }
  }
  const LegSegment leg = LegSegment::From(0.97, -1.1, 1.0, 0.5, kW);
  auto err = [&](int steps) {
    double u, ud, ur, udr;
    AngleSegment(leg, 0.15, -1.3, 1.0, kG, AngleOrder::kLinear, 0.22, steps).Eval(0.22, u, ud);
    IntegrateU(leg, 0.15, -1.3, 0.22, ur, udr);
    return std::fabs(u - ur);
  };
  const double ratio = err(4) / err(8);
  EXPECT_GT(ratio, 10.0);
  EXPECT_LT(ratio, 24.0);
}

// With the leg held at constant length (A = B = v = 0) eq. (8) is u'' = (g / r0) u, solved by
// u0 cosh(lambda t) + ud0 / lambda sinh(lambda t); the mesh's interpolation error is O(h^4).
TEST(AslipApprox, LinearAngleMatchesTheClosedFormOnAConstantLeg) {
  const LegSegment leg = LegSegment::From(1.0, 0.0, 1.0, 0.0, kW);
  const double lam = std::sqrt(kG / 1.0);
  const AngleSegment ang(leg, 0.2, 0.4, 1.0, kG, aslip_approx::AngleOrder::kLinear, 0.3, 32);
  for (double t : {0.05, 0.15, 0.3}) {
    double u, ud;
    ang.Eval(t, u, ud);
    EXPECT_NEAR(u, 0.2 * std::cosh(lam * t) + 0.4 / lam * std::sinh(lam * t), 1e-8);
    EXPECT_NEAR(ud, 0.2 * lam * std::sinh(lam * t) + 0.4 * std::cosh(lam * t), 1e-7);
  }
}

// The approximate map with the linear angle solution against the numerical map: its apex-speed
// error is a small fraction of the first-order map's (issue 14: the truncation is the error;
// the paper's examples imply errors of a few per cent). Errors in m/s, i.e. per cent of l0/tau
// with tau = 1 s, as eq. (13)'s PE_xdot (relative errors blow up where the apex speed is ~0).
TEST(AslipApprox, LinearAngleMapIsCloseToTheNumericalMap) {
  AslipParams p;
  p.k = 20 * p.mass * p.g;
  AslipParams pl = p;
  pl.approx_angle = 1;
  AslipModel first(p, {}), lin(pl, {});
  Vec s(2), u(3);
  double e_first = 0, e_lin = 0, worst_lin = 0;
  int n = 0;
  for (double y : {1.2, 1.6, 2.0})
    for (double xd : {1.0, 2.0, 3.0})
      for (double th : {95.0, 105.0, 115.0}) {
        s << y, xd;
        u << th * kPi / 180, 0.02, -0.01;
        const MapResult a = first.MapApproximate(s, u), b = lin.MapApproximate(s, u),
                        nn = first.MapNumerical(s, u);
        if (!a.status.ok() || !b.status.ok() || !nn.status.ok()) continue;
        e_first += std::fabs(a.next[1] - nn.next[1]);
        e_lin += std::fabs(b.next[1] - nn.next[1]);
        worst_lin = std::max(worst_lin, std::fabs(b.next[1] - nn.next[1]));
        ++n;
      }
  ASSERT_GE(n, 12);
  e_first /= n;
  e_lin /= n;
  std::printf("mean |apex speed error|: first order %.4f m/s, linear %.4f m/s (worst %.4f)\n",
              e_first, e_lin, worst_lin);
  EXPECT_LT(e_lin, 0.01);  // 1 % of l0/tau on average
  EXPECT_LT(e_lin, 0.1 * e_first);
}

// The constant-velocity transition forms reduce to the settled ones as v_c -> 0: the whole
// approximate map with targets that l_c never reaches (v_c tiny) equals the one with l_c = 0.
TEST(AslipApprox, TransitionReducesToSettledAsVcToZero) {
  AslipParams p;
  p.k = 20 * p.mass * p.g;
  Vec s(2), u(3), u0(3);
  s << 1.4, 2.0;
  u << 103 * kPi / 180, 0.05, -0.05;
  u0 << 103 * kPi / 180, 0.0, 0.0;
  const MapResult r0 = AslipModel(p, {}).MapApproximate(s, u0);
  ASSERT_TRUE(r0.status.ok());
  double prev = 1.0;
  for (double vc : {1e-2, 1e-4, 1e-6}) {
    p.v_c = vc;
    const MapResult r = AslipModel(p, {}).MapApproximate(s, u);
    ASSERT_TRUE(r.status.ok());
    const double d = std::fabs(r.next[0] - r0.next[0]) + std::fabs(r.next[1] - r0.next[1]);
    EXPECT_LT(d, 50 * vc);
    EXPECT_LT(d, prev);
    prev = d;
  }
}

// Approximate vs numerical map: close for a small angular span (the small-angle and
// small-eps assumptions hold), and increasingly apart as the span grows (sec. III-A).
TEST(AslipApprox, AgreesForSmallSpansDivergesForLarge) {
  AslipParams p;
  p.k = 20 * p.mass * p.g;
  AslipModel m(p, {});
  Vec s(2), u(3);
  auto err = [&](double th_deg, double xd, double c1, double c2) {
    s << 1.3, xd;
    u << th_deg * kPi / 180, c1, c2;
    const MapResult a = m.MapApproximate(s, u), n = m.MapNumerical(s, u);
    EXPECT_TRUE(a.status.ok() && n.status.ok()) << th_deg;
    return 100 * std::max(std::fabs(a.next[0] - n.next[0]), std::fabs(a.next[1] - n.next[1]));
  };
  const double e_small = err(93, 0.6, 0.02, 0.01);
  const double e_mid = err(100, 1.5, 0.02, 0.01);
  const double e_large = err(110, 3.0, 0.02, 0.01);
  EXPECT_LT(e_small, 1.0);  // percent of l0 (or l0/tau)
  EXPECT_LT(e_small, e_mid);
  EXPECT_LT(e_mid, e_large);
  // Higher stiffness, smaller mean error (Fig. 9's trend; the paper's claim is about means,
  // single points need not follow it): a small deterministic ensemble.
  auto mean_err = [&](double gamma) {
    AslipParams q = p;
    q.k = gamma * q.mass * q.g;
    AslipModel mq(q, {});
    double sum = 0;
    int n = 0;
    for (double y : {1.2, 1.6, 2.0})
      for (double xd : {1.0, 2.0})
        for (double th : {95.0, 105.0}) {
          s << y, xd;
          u << th * kPi / 180, 0.02, -0.01;
          const MapResult a = mq.MapApproximate(s, u), nn = mq.MapNumerical(s, u);
          if (!a.status.ok() || !nn.status.ok()) continue;
          sum += std::fabs(a.next[0] - nn.next[0]) + std::fabs(a.next[1] - nn.next[1]);
          ++n;
        }
    EXPECT_GE(n, 6);
    return sum / n;
  };
  EXPECT_LT(mean_err(100), 0.7 * mean_err(20));
}

// The approximate leg length is exact while unsaturated: the bottom time and leg length of
// both maps agree to integration accuracy (the angle enters only through l_nl, which is
// cancelled, so only the take-off differs).
TEST(AslipApprox, BottomOfStanceIsExact) {
  AslipParams p;
  p.k = 20 * p.mass * p.g;
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = 1e-11;
  AslipModel m(p, o);
  Vec s(2), u(3);
  for (auto [c1, c2] : {std::pair{0.05, -0.05}, {-0.03, 0.02}, {0.0, 0.0}}) {
    s << 1.4, 2.0;
    u << 103 * kPi / 180, c1, c2;
    const MapResult a = m.MapApproximate(s, u), n = m.MapNumerical(s, u);
    ASSERT_TRUE(a.status.ok() && n.status.ok());
    EXPECT_NEAR(a.extras[AslipModel::kBottomTime], n.extras[AslipModel::kBottomTime], 1e-9);
    EXPECT_NEAR(a.extras[AslipModel::kBottomL], n.extras[AslipModel::kBottomL], 1e-9);
  }
}

}  // namespace
}  // namespace hopstab::models
