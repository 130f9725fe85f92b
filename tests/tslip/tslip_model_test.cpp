// TSLIP model in the engine: the VPP property of the stance force, the symmetric fixed point,
// guard crossings, the block structure of eq. (7) and the paper's lambda_max.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analyses/stability_analysis.hpp"
#include "models/registry.hpp"
#include "packages/registry.hpp"
#include "packages/tslip/tslip.hpp"
#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"

namespace hopstab {
namespace {
using models::TslipModel;
using models::TslipParams;
using models::TslipStance;
using models::Vec;

constexpr double kPi = 3.14159265358979323846;

TslipParams Human(double k_tilde, double mu, double r_vpp) {
  TslipParams p;  // Table I defaults: m 80, J 4.58, r_com 0.1, l0 1
  p.k = k_tilde * p.mass * p.g / p.l0;
  p.mu = mu;
  p.r_vpp = r_vpp;
  return p;
}
hybrid::IntegratorOptions Tight(double tol) {
  hybrid::IntegratorOptions o;
  o.rtol = tol;
  o.atol = tol;
  return o;
}
Vec Apex(double y, double phi, double xd, double phid) {
  Vec s(4);
  s << y, phi, xd, phid;
  return s;
}

// The ground reaction force from the equations of motion (m a = GRF + m g), and the VPP from
// its definition: r_vpp from the CoM at angle (phi - gamma). The force line through the foot
// (origin) must pass through the VPP, and the trunk moment about the CoM must be that of the
// GRF acting at the VPP.
void CheckVpp(const TslipParams& p, double gamma, const TslipStance::State& s) {
  TslipStance st(p, gamma);
  TslipStance::State d;
  st.Flow(0, 0.0, s, d);
  const double fx = p.mass * d[TslipStance::kXd];
  const double fy = p.mass * (d[TslipStance::kYd] + p.g);
  const double phi = s[TslipStance::kPhi];
  const double vx = s[TslipStance::kX] + p.r_vpp * std::cos(phi - gamma);
  const double vy = s[TslipStance::kY] + p.r_vpp * std::sin(phi - gamma);
  const double f = std::hypot(fx, fy), r = std::hypot(vx, vy);
  if (f < 1e-9) return;  // no force at the rest length
  EXPECT_NEAR((fx * vy - fy * vx) / (f * r), 0.0, 1e-13) << "GRF misses the VPP";
  EXPECT_GT(fx * vx + fy * vy, 0.0) << "GRF points away from the VPP";
  // Moment about the CoM of the GRF applied on its line of action (at the VPP).
  const double mx = p.r_vpp * std::cos(phi - gamma), my = p.r_vpp * std::sin(phi - gamma);
  EXPECT_NEAR(p.inertia * d[TslipStance::kPhid], mx * fy - my * fx, 1e-9 * f);
  // The component along the leg is the spring force k (l0 - l).
  const double hx = s[TslipStance::kX] - p.r_com * std::cos(phi);
  const double hy = s[TslipStance::kY] - p.r_com * std::sin(phi);
  const double l = std::hypot(hx, hy);
  EXPECT_NEAR((fx * hx + fy * hy) / l, p.k * (p.l0 - l), 1e-9 * f);
}

TEST(TslipVpp, ForcePointsThroughVppAtSampledStates) {
  const TslipParams p = Human(10, 0.5, 0.08);
  for (double gamma : {0.0, 0.2, -0.35})
    for (double phi_deg : {60.0, 90.0, 115.0})
      for (double leg_deg : {70.0, 90.0, 105.0})
        for (double l : {0.7, 0.95}) {
          const double phi = phi_deg * kPi / 180, th = leg_deg * kPi / 180;
          TslipStance::State s = {l * std::cos(th) + p.r_com * std::cos(phi),
                                  l * std::sin(th) + p.r_com * std::sin(phi),
                                  phi,
                                  0.3,
                                  -0.5,
                                  1.0};
          CheckVpp(p, gamma, s);
        }
}

struct Recorder {
  std::vector<TslipStance::State> xs;
  void Step(int, double, const TslipStance::State& x) { xs.push_back(x); }
  void Event(int, int, double, const TslipStance::State&) {}
};

TEST(TslipVpp, ForcePointsThroughVppAlongAPerturbedStance) {
  const TslipParams p = Human(10, 0.5, 0.08);
  const double gamma = 0.1;
  TslipModel m(p, Tight(1e-10));
  models::Trajectory traj;
  models::MapResult r =
      m.Map(Apex(1.125, 70 * kPi / 180, 0.6, 0.5), Vec::Constant(1, gamma), &traj);
  ASSERT_TRUE(r.status.ok()) << OutcomeName(r.status.code);
  int n = 0;
  for (size_t i = 0; i < traj.t.size(); ++i) n += traj.domain[i] == 1;
  EXPECT_GT(n, 10);
  // Re-run the stance directly from the touch-down state to get foot-relative states.
  TslipStance st(p, gamma);
  const double th = r.extras[TslipModel::kTdLegAngle];
  const double t_td = r.td_time;
  const double phi_td = 70 * kPi / 180 + 0.5 * t_td;
  TslipStance::State x0 = {p.l0 * std::cos(th) + p.r_com * std::cos(phi_td),
                           p.l0 * std::sin(th) + p.r_com * std::sin(phi_td),
                           phi_td,
                           0.6,
                           -p.g * t_td,
                           0.5};
  Recorder rec;
  auto sim = hybrid::Simulate(st, 0, 0.0, x0, Tight(1e-10), rec);
  ASSERT_EQ(sim.outcome, Outcome::kSectionReached);
  EXPECT_NEAR(sim.t, r.stance_time, 1e-9);
  for (const auto& x : rec.xs) CheckVpp(p, gamma, x);
}

// Vertical hop with an upright trunk: a 1-D spring-mass system. Stance time of
// c'' = -w^2 c + g from c = 0, c' = v: T = (pi + 2 atan(g / (w v))) / w.
TEST(TslipModel, SymmetricFixedPointAndVerticalHopTime) {
  const TslipParams p = Human(10, 0.5, 0.08);
  TslipModel m(p, Tight(1e-12));
  const Vec s = Apex(1.125, kPi / 2, 0, 0);
  models::MapResult r = m.Map(s, m.NominalInput());
  ASSERT_TRUE(r.status.ok());
  EXPECT_LT((r.next - s).cwiseAbs().maxCoeff(), 1e-10);
  const double drop = 1.125 - p.r_com - p.l0;  // foot clearance at apex: 2.5 cm
  const double v = std::sqrt(2 * p.g * drop), w = std::sqrt(p.k / p.mass);
  const double t_flight = 2 * std::sqrt(2 * drop / p.g);
  const double t_stance = (kPi + 2 * std::atan(p.g / (w * v))) / w;
  EXPECT_NEAR(r.stance_time, t_stance, 1e-9);
  EXPECT_NEAR(r.step_time, t_flight + t_stance, 1e-9);
  EXPECT_NEAR(r.extras[TslipModel::kTdLegAngle], kPi / 2, 1e-15);

  poincare::NewtonOptions no;
  poincare::FixedPointResult fp =
      poincare::FindFixedPoint(m, Apex(1.125, 1.5, 0.05, 0.1), m.NominalInput(), {0}, no);
  ASSERT_TRUE(fp.status.ok()) << fp.status.message;
  EXPECT_NEAR(fp.s[1], kPi / 2, 1e-9);
  EXPECT_NEAR(fp.s[2], 0, 1e-9);
  EXPECT_NEAR(fp.s[3], 0, 1e-9);
}

TEST(TslipModel, FlowsFiniteAndGuardsCrossInTheirDirections) {
  const TslipParams p = Human(10, 0.5, 0.08);
  TslipStance st(p, 0.1);
  EXPECT_EQ(st.Direction(0, TslipStance::kTakeOff), hybrid::GuardDirection::kRising);
  EXPECT_EQ(st.Direction(0, TslipStance::kFell), hybrid::GuardDirection::kFalling);
  EXPECT_EQ(st.Direction(0, TslipStance::kBottom), hybrid::GuardDirection::kFalling);
  const double th = 80 * kPi / 180, phi = 80 * kPi / 180;
  TslipStance::State x0 = {p.l0 * std::cos(th) + p.r_com * std::cos(phi),
                           p.l0 * std::sin(th) + p.r_com * std::sin(phi),
                           phi,
                           0.5,
                           -0.8,
                           0.3};
  Recorder rec;
  auto sim = hybrid::Simulate(st, 0, 0.0, x0, Tight(1e-10), rec);
  ASSERT_EQ(sim.outcome, Outcome::kSectionReached);
  EXPECT_EQ(sim.guard, TslipStance::kTakeOff);
  ASSERT_GT(rec.xs.size(), 3u);
  for (const auto& x : rec.xs) {
    TslipStance::State d;
    st.Flow(0, 0, x, d);
    for (double v : d) EXPECT_TRUE(std::isfinite(v));
  }
  // Before the crossing the take-off guard is negative (leg compressed), at it zero.
  EXPECT_LT(st.GuardValue(0, TslipStance::kTakeOff, 0, rec.xs[rec.xs.size() - 2]), 0.0);
  EXPECT_NEAR(st.GuardValue(0, TslipStance::kTakeOff, 0, sim.x), 0.0, 1e-10);
  // A very soft leg bottoms out (falling through l_min); a leg placed too flat lets the CoM
  // fall to the ground.
  TslipParams soft = p;
  soft.k = 0.5 * p.mass * p.g / p.l0;
  soft.l_min = 0.6;
  auto sb = hybrid::Simulate(TslipStance(soft, 0.0), 0, 0.0, x0, Tight(1e-10));
  EXPECT_EQ(sb.outcome, Outcome::kBottomedOut);
  // Touch-down in the map: the foot height decreases through zero; the leg starts at l0.
  TslipModel m(p, Tight(1e-10));
  EXPECT_EQ(m.Map(Apex(1.05, kPi / 2, 0, 0), m.NominalInput()).status.code, Outcome::kApexTooLow);
}

TEST(TslipModel, JacobianBlockStructureOfEq7) {
  TslipModel m(Human(10, 0.5, 0.08), Tight(1e-11));
  const Vec s = Apex(1.125, kPi / 2, 0, 0);
  auto a = poincare::MapJacobianFd(m, s, m.NominalInput(), 1e-5, true);
  auto b = poincare::MapJacobianFd(m, s, m.NominalInput(), 1e-4, true);
  ASSERT_TRUE(a.status.ok() && b.status.ok());
  // Two step sizes agree (central differences, error O(h^2)).
  EXPECT_LT((a.A - b.A).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((a.B - b.B).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_NEAR(a.A(0, 0), 1.0, 1e-6);
  for (int j = 1; j < 4; ++j) {
    EXPECT_NEAR(a.A(0, j), 0.0, 1e-6);
    EXPECT_NEAR(a.A(j, 0), 0.0, 1e-6);
  }
  EXPECT_NEAR(a.B(0, 0), 0.0, 1e-6);
  EXPECT_GT(a.B.cwiseAbs().maxCoeff(), 0.1);
  // B_r = 0: r_vpp has no effect on the upright vertical hop.
  TslipModel m2(Human(10, 0.5, 0.2), Tight(1e-11));
  auto r1 = m.Map(s, m.NominalInput()), r2 = m2.Map(s, m2.NominalInput());
  EXPECT_LT((r1.next - r2.next).cwiseAbs().maxCoeff(), 1e-12);
}

// Paper, sec. III-A: VPPC-FP with [k~, mu, r_VPP] = [10, 0.5, 0.08] m has lambda_max = 0.865.
// Through the generic `stability` analysis and the registry, as a job runs it.
TEST(TslipRegression, LambdaMaxOfTheFixedVppExample) {
  const models::ModelEntry* e = packages::FindModel("tslip");
  ASSERT_NE(e, nullptr);
  ParamSet mp = ParamSet::Resolve(e->params, {{"k_tilde", 10}, {"mu", 0.5}, {"r_vpp", 0.08}},
                                  "test", "model");
  hybrid::IntegratorOptions io = Tight(1e-11);
  auto model = e->make(mp, io, "test");
  analyses::AnalysisEntry ae = analyses::StabilityAnalysis::Entry();
  ParamSet ap =
      ParamSet::Resolve(ae.params(*e), {{"y", 1.125}, {"phi", kPi / 2}, {"xdot", 0}, {"phidot", 0}},
                        "test", "analysis");
  auto an = ae.make(ap, *model, "test");
  size_t n = 0;
  for (const auto& f : an->Fields()) n += f.size();
  std::vector<double> out(n, std::nan(""));
  analyses::PointContext ctx{*model, ap, 0, 1};
  ASSERT_TRUE(an->Run(ctx, out.data()).ok());
  size_t off = 0;
  double lambda = std::nan("");
  for (const auto& f : an->Fields()) {
    if (f.name == "lambda_max") lambda = out[off];
    off += f.size();
  }
  EXPECT_NEAR(lambda, 0.865, 1e-3);
}

}  // namespace
}  // namespace hopstab
