// Sensitivities through guards (hybrid/sensitivity.hpp) against closed forms: a ball that
// falls, bounces with restitution e (a reset that changes the state and continues in a new
// flow phase) and stops at its next apex; and the state trajectory is Simulate's, bit for bit.
#include "hybrid/sensitivity.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace hopstab::hybrid {
namespace {

// State (y, v), y'' = -g. Domain 0: falling to the ground, guard y falling through 0, reset
// v -> -e v, continue in domain 1. Domain 1: rising, guard v falling through 0 = apex, stop.
struct BouncingBall {
  static constexpr int kDim = 2;
  using State = std::array<double, 2>;
  double g = 9.81, e = 0.8, c = 0.0;  // c: quadratic drag (0 for the closed forms)
  void Flow(int, double, const State& x, State& d) const {
    d[0] = x[1];
    d[1] = -g - c * x[1] * std::fabs(x[1]);
  }
  int NumGuards(int) const { return 1; }
  GuardDirection Direction(int, int) const { return GuardDirection::kFalling; }
  double GuardValue(int dom, int, double, const State& x) const { return dom == 0 ? x[0] : x[1]; }
  Jump OnGuard(int dom, int, double, State& x) const {
    if (dom == 1) return Jump::Stop(Outcome::kSectionReached);
    x[1] = -e * x[1];
    return Jump::Continue(1);
  }
  void FlowJacobian(int, double, const State& x, double* J) const {
    J[0] = 0;
    J[1] = 1;
    J[2] = 0;
    J[3] = -2.0 * c * std::fabs(x[1]);
  }
  double GuardGradient(int dom, int, double, const State&, double* dg) const {
    dg[0] = dom == 0 ? 1.0 : 0.0;
    dg[1] = dom == 0 ? 0.0 : 1.0;
    return 0.0;
  }
  void ResetJacobian(int dom, int, double, const State&, double* R) const {
    R[0] = 1;
    R[1] = 0;
    R[2] = 0;
    R[3] = dom == 0 ? -e : 1.0;
  }
};

IntegratorOptions Tight() {
  IntegratorOptions o;
  o.rtol = o.atol = 1e-12;
  return o;
}

TEST(Sensitivity, BounceThenApexMatchesClosedForm) {
  const BouncingBall b;
  const double y0 = 1.3, v0 = 0.4;
  // Seed: q = (y0, v0), S0 = identity.
  const auto r = SimulateSensitivity<2>(b, 0, 0.0, {y0, v0}, {1, 0, 0, 1}, Tight());
  ASSERT_EQ(r.sim.outcome, Outcome::kSectionReached);
  ASSERT_EQ(r.sim.events, 2);
  // Impact speed w = sqrt(v0^2 + 2 g y0), impact time t1 = (v0 + w) / g; after the bounce the
  // ball rises at e w to the apex y* = (e w)^2 / (2 g) at T = t1 + e w / g.
  const double g = b.g, e = b.e;
  const double w = std::sqrt(v0 * v0 + 2 * g * y0);
  const double T = (v0 + w) / g + e * w / g;
  EXPECT_NEAR(r.sim.t, T, 1e-10);
  EXPECT_NEAR(r.sim.x[0], e * e * w * w / (2 * g), 1e-10);
  // dw/dy0 = g / w, dw/dv0 = v0 / w.
  const double dw[2] = {g / w, v0 / w};
  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE(j);
    // dy*/dq = e^2 w dw/dq / g; at the apex the velocity stays 0 whatever q (the event-time
    // correction must cancel the flow's -g dT/dq exactly).
    EXPECT_NEAR(r.S[0 * 2 + j], e * e * w * dw[j] / g, 1e-8);
    EXPECT_NEAR(r.S[1 * 2 + j], 0.0, 1e-8);
    const double dT = ((j == 1 ? 1.0 : 0.0) + dw[j] + e * dw[j]) / g;
    EXPECT_NEAR(r.dt_end[j], dT, 1e-8);
  }
}

TEST(Sensitivity, StateTrajectoryIsSimulatesBitForBit) {
  BouncingBall b;
  b.c = 0.3;  // nonlinear, so the integrator is not exact and step sizes matter
  IntegratorOptions o;
  o.rtol = o.atol = 1e-8;
  const BouncingBall::State x0 = {1.3, 0.4};
  const auto a = Simulate(b, 0, 0.0, x0, o);
  const auto r = SimulateSensitivity<2>(b, 0, 0.0, x0, {1, 0, 0, 1}, o);
  EXPECT_EQ(a.outcome, r.sim.outcome);
  EXPECT_EQ(a.steps, r.sim.steps);
  EXPECT_EQ(a.events, r.sim.events);
  EXPECT_EQ(0, std::memcmp(&a.t, &r.sim.t, sizeof a.t));
  EXPECT_EQ(0, std::memcmp(a.x.data(), r.sim.x.data(), sizeof a.x));
  // And the sensitivity against central differences of Simulate (h = 1e-6, tight tolerances).
  const IntegratorOptions t = Tight();
  for (int j = 0; j < 2; ++j) {
    const double h = 1e-6;
    BouncingBall::State xp = x0, xm = x0;
    xp[j] += h;
    xm[j] -= h;
    const auto p = Simulate(b, 0, 0.0, xp, t), m = Simulate(b, 0, 0.0, xm, t);
    const auto e = SimulateSensitivity<2>(b, 0, 0.0, x0, {1, 0, 0, 1}, t);
    for (int i = 0; i < 2; ++i)
      EXPECT_NEAR(e.S[i * 2 + j], (p.x[i] - m.x[i]) / (2 * h), 1e-6) << i << "," << j;
    EXPECT_NEAR(e.dt_end[j], (p.t - m.t) / (2 * h), 1e-6) << j;
  }
}

}  // namespace
}  // namespace hopstab::hybrid
