// Hand-derived checks of the moving-mass hopper (Ambrose & Ames, eqs. 1-7): constraint forces
// of a resting hopper, the plastic resets, and energy bookkeeping over a hop. Expected values
// come from Newton's laws and momentum balances written out here, not from the model code.
#include <gtest/gtest.h>

#include <cmath>

#include "packages/moving_mass/moving_mass.hpp"

namespace hopstab::models {
namespace {

using MM = MovingMass;

MovingMassParams Double() { return MovingMassParams{}; }
MovingMassParams Single() {
  MovingMassParams p;
  p.springs = 1;
  p.k_p = 0.0;
  p.c_p = 5.0;
  return p;
}

MM::Vec6 X(double zb, double y, double d, double zbd, double yd, double dd) {
  MM::Vec6 x;
  x << zb, y, d, zbd, yd, dd;
  return x;
}

// Independent energy: T from the three mass velocities, V from their heights and the springs.
double Energy(const MovingMassParams& p, const MM::Vec6& x) {
  const double vb = x[3], vm = x[3] - x[4], vf = x[3] + x[5];
  const double T = 0.5 * (p.m_b * vb * vb + p.m_m * vm * vm + p.m_f * vf * vf);
  const double zb = x[0], zm = x[0] - x[1], zf = x[0] + x[2];
  const double V = p.g * (p.m_b * zb + p.m_m * zm + p.m_f * zf) + 0.5 * p.k_p * x[1] * x[1] +
                   0.5 * p.k_s * x[2] * x[2];
  return T + V;
}

TEST(MovingMassModel, RestingHopperGroundForceIsTotalWeight) {
  const MovingMassParams p = Double();
  const MM mm(p);
  const double W = (p.m_b + p.m_m + p.m_f) * p.g;
  // D3 at rest: the mover sits on the parallel spring (k_p y = M_m g), the series spring
  // carries body + mover (k_s delta = (M_b + M_m) g).
  const MM::Vec6 x3 = X(p.l_b - (p.m_b + p.m_m) * p.g / p.k_s, p.m_m * p.g / p.k_p,
                        (p.m_b + p.m_m) * p.g / p.k_s, 0, 0, 0);
  EXPECT_NEAR(mm.GroundForce(MM::kD3, x3, 0.0), W, 1e-9 * W);
  EXPECT_NEAR(mm.Accel(MM::kD3, x3, 0.0).norm(), 0.0, 1e-9);
  // D4 at rest with the mover on its stop: N is still the weight, and the stop would have to
  // pull the mover up with its weight (F_stop = -M_m g), so it releases.
  const MM::Vec6 x4 = X(x3[0], 0.0, x3[2], 0, 0, 0);
  EXPECT_NEAR(mm.GroundForce(MM::kD4, x4, 0.0), W, 1e-9 * W);
  EXPECT_NEAR(mm.StopForce(MM::kD4, x4, 0.0), -p.m_m * p.g, 1e-9 * W);
  EXPECT_NEAR(mm.Accel(MM::kD4, x4, 0.0).norm(), 0.0, 1e-9);
  // Single spring: the actuator holds the mover (u = -M_m g); N = weight, at rest.
  const MM ms(Single());
  const MM::Vec6 xs = X(x3[0], 0.03, x3[2], 0, 0, 0);
  EXPECT_NEAR(ms.GroundForce(MM::kD3, xs, -p.m_m * p.g), W, 1e-9 * W);
  EXPECT_NEAR(ms.Accel(MM::kD3, xs, -p.m_m * p.g).norm(), 0.0, 1e-9);
  // While the foot is on the ground, N = k_s delta + c_s delta' + M_f g (foot at rest).
  const MM::Vec6 xm = X(0.28, 0.01, 0.02, 0.7, -0.4, -0.7);
  EXPECT_NEAR(mm.GroundForce(MM::kD3, xm, 40.0), p.k_s * 0.02 + p.c_s * -0.7 + p.m_f * p.g,
              1e-9 * W);
}

TEST(MovingMassModel, TouchDownZeroesOnlyTheFootVelocity) {
  const MovingMassParams p = Double();
  const MM mm(p);
  const MM::Vec6 xm = X(0.3, 0.01, 0.001, -2.0, 0.3, 0.1);
  const MM::Vec6 xp = mm.dyn(MM::kD3).reset * xm;
  EXPECT_NEAR(xp[3], -2.0, 1e-12);         // body velocity unchanged
  EXPECT_NEAR(xp[4], 0.3, 1e-12);          // mover velocity unchanged
  EXPECT_NEAR(xp[3] + xp[5], 0.0, 1e-12);  // foot stopped
  EXPECT_EQ((xp.head<3>() - xm.head<3>()).norm(), 0.0);
  // Energy lost = the foot's kinetic energy.
  const double vf = xm[3] + xm[5];
  EXPECT_NEAR(Energy(p, xm) - Energy(p, xp), 0.5 * p.m_f * vf * vf, 1e-12);
}

TEST(MovingMassModel, PlasticStopImpactConservesMomentum) {
  const MovingMassParams p = Double();
  const MM mm(p);
  auto momentum = [&](const MM::Vec6& x) {
    return p.m_b * x[3] + p.m_m * (x[3] - x[4]) + p.m_f * (x[3] + x[5]);
  };
  // On the ground (foot at rest), mover coming up onto its stop: D3 -> D4.
  const MM::Vec6 xm = X(0.28, 0.0, 0.02, 0.5, -1.2, -0.5);
  const MM::Vec6 xp = mm.dyn(MM::kD4).reset * xm;
  EXPECT_NEAR(momentum(xp), momentum(xm), 1e-12);
  EXPECT_NEAR(xp[4], 0.0, 1e-12);
  EXPECT_NEAR(xp[3], (p.m_b * 0.5 + p.m_m * (0.5 + 1.2)) / (p.m_b + p.m_m), 1e-12);
  EXPECT_NEAR(xp[3] + xp[5], 0.0, 1e-12);
  const double mu = p.m_b * p.m_m / (p.m_b + p.m_m);
  EXPECT_NEAR(Energy(p, xm) - Energy(p, xp), 0.5 * mu * 1.2 * 1.2, 1e-12);
  // In flight (D2 -> D1) the foot hangs on its spring: its velocity does not jump.
  const MM::Vec6 fm = X(0.5, 0.0, 0.001, 1.0, -0.8, 0.3);
  const MM::Vec6 fp = mm.dyn(MM::kD1).reset * fm;
  EXPECT_NEAR(momentum(fp), momentum(fm), 1e-12);
  EXPECT_NEAR(fp[4], 0.0, 1e-12);
  EXPECT_NEAR(fp[3] + fp[5], fm[3] + fm[5], 1e-12);
}

// Records every event's energy jump (state before from the last Step, after from Event).
struct ImpactObserver {
  MovingMassParams p;
  MM::State last{};
  double impact_loss = 0.0;
  std::vector<int> domains;
  void Step(int, double, const MM::State& x) { last = x; }
  void Event(int, int, double, const MM::State& x) {
    impact_loss += Energy(p, MovingMassSystem::Q(last)) - Energy(p, MovingMassSystem::Q(x));
    domains.push_back(-1);
  }
};

TEST(MovingMassModel, EnergyBookkeepingOverAHop) {
  for (const MovingMassParams& p : {Double(), Single()}) {
    const MM mm(p);
    // A constant force after touch-down (down for the double spring; up, holding the mover
    // against the body's deceleration, for the single spring), then none.
    Playback pb;
    const double push = p.springs == 1 ? -70.0 : 60.0;
    const double t_push = p.springs == 1 ? 0.1 : 0.04;
    pb.phases.push_back({0.0, t_push, 1, {push, push, push}, {0, 0, 0}, {0, 0, 0}});
    pb.phases.push_back({t_push, 10.0, 1, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}});
    pb.tau_apex = 0.5;
    const MovingMassSystem sys(mm, &pb);
    MM::State x0{};
    x0[MM::kZb] = p.l_b + 0.2;
    x0[MM::kY] = p.springs == 1 ? 0.04 : 0.0;
    x0[MM::kTau] = pb.tau_apex;
    hybrid::IntegratorOptions opt;
    opt.rtol = opt.atol = 1e-11;
    opt.max_step = 1e-3;
    ImpactObserver obs{p, {}, 0.0, {}};
    const int d0 = p.springs == 1 ? MM::kD2 : MM::kD1;
    const auto r = hybrid::Simulate(sys, d0, 0.0, x0, opt, obs);
    // The bookkeeping holds wherever the hop ends (the single spring's crude push may run the
    // mover into the end of its stroke before the apex).
    if (p.springs == 2) {
      ASSERT_EQ(r.outcome, Outcome::kSectionReached) << OutcomeName(r.outcome);
    }
    ASSERT_GE(r.events, 1);
    const double dE = Energy(p, MovingMassSystem::Q(r.x)) - Energy(p, MovingMassSystem::Q(x0));
    const double budget = r.x[MM::kWu] - r.x[MM::kWd] - obs.impact_loss;
    EXPECT_NEAR(dE, budget, 1e-6) << "springs " << p.springs;
    EXPECT_GT(std::fabs(r.x[MM::kWu]), 0.1);  // the push did work
    EXPECT_GT(obs.impact_loss, 0.0);
  }
}

TEST(MovingMassModel, PassiveDoubleSpringHopVisitsD1D3D4D1AndLosesHeight) {
  const MovingMassParams p = Double();
  hybrid::IntegratorOptions opt;
  opt.rtol = opt.atol = 1e-10;
  opt.max_step = 1e-3;
  const MovingMassModel m(p, opt);
  Vec s = Vec::Zero(5);
  s[0] = p.l_b + 0.3;
  Trajectory tr;
  const MapResult r = m.Map(s, Vec(0), &tr);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  std::vector<int> seq;
  for (int d : tr.domain)
    if (seq.empty() || seq.back() != d) seq.push_back(d);
  EXPECT_EQ(seq, (std::vector<int>{1, 3, 4, 1}));
  EXPECT_LT(r.next[0], s[0]);
  EXPECT_GT(r.next[0], s[0] - 0.3);
  // Lost apex energy = viscous + impact losses (no actuator).
  EXPECT_NEAR(r.extras[MovingMassModel::kActWork], 0.0, 1e-12);
}

TEST(MovingMassModel, ResetsAreProjectionsOntoTheConstraints) {
  const MM mm(Double());
  const MM::Vec6 x = X(0.3, 0.01, 0.002, -1.3, 0.7, 0.4);
  for (int d = 0; d < MM::kNumDomains; ++d) {
    const MM::Vec6 once = mm.dyn(d).reset * x, twice = mm.dyn(d).reset * once;
    EXPECT_LT((once - twice).norm(), 1e-12) << "domain " << d;  // idempotent
    // The constrained velocities vanish after the reset.
    if (mm.dyn(d).has_stop) {
      EXPECT_NEAR(once[4], 0.0, 1e-12);
    }
    if (mm.dyn(d).has_ground) {
      EXPECT_NEAR(once[3] + once[5], 0.0, 1e-12);
    }
  }
}

TEST(MovingMassModel, UnilateralStopReleasesTheMoverDescending) {
  // Without the flight latch the stop cannot pull: descending, the body's damping c_b makes
  // the body fall slower than the mover, so the mover leaves its stop (D1 -> D2) and sinks
  // onto the parallel spring by about M_m c_b |zb'| / (M_0 k_p).
  MovingMassParams p = Double();
  p.flight_latch = false;
  hybrid::IntegratorOptions opt;
  opt.rtol = opt.atol = 1e-11;
  opt.max_step = 1e-3;
  const MovingMassModel m(p, opt);
  Vec s = Vec::Zero(5);
  s[0] = p.l_b + 0.3;
  Trajectory tr;
  const MapResult r = m.Map(s, Vec(0), &tr);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  ASSERT_GE(tr.domain.size(), 2u);
  EXPECT_EQ(tr.domain[0], 2);  // the mover is free from the apex on
  // Just before touch-down (the last D2 sample of the descent), y is near the quasi-static
  // deflection.
  size_t j = 0;
  while (j + 1 < tr.domain.size() && tr.domain[j + 1] == 2) ++j;
  const double v = std::fabs(tr.x[j][3]);
  const double y_qs = p.m_m * p.c_b * v / (p.m_0() * p.k_p);
  EXPECT_GT(tr.x[j][1], 0.0);
  EXPECT_NEAR(tr.x[j][1], y_qs, 0.5 * y_qs);
}

}  // namespace
}  // namespace hopstab::models
