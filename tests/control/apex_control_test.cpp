// One-step apex control and the adaptive law (Piovan & Byl, sec. V-A, V-B) on the active SLIP.
#include "control/apex_control.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "packages/aslip/aslip.hpp"

namespace hopstab::control {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

models::AslipParams Table1() {
  models::AslipParams p;           // Table I defaults
  p.k = 20 * p.mass * p.g / p.l0;  // gamma = 20
  p.theta_td = 103 * kDeg;
  return p;
}

hybrid::IntegratorOptions Tol() {
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = 1e-10;
  return o;
}

ApexControlOptions Options(const models::Model& m, InnerMap inner) {
  ApexControlOptions o;
  o.inner = inner;
  o.lower = Vec(3);
  o.upper = Vec(3);
  o.lower << 85 * kDeg, -0.05, -0.05;
  o.upper << 170 * kDeg, 0.05, 0.05;
  o.scale = Vec::Ones(int(m.State().size()));
  return o;
}

// Eq. (14) written out for the 2-D apex, l0 = 1 m, tau = 1 s.
double PercentDistance(const Vec& a, const Vec& b) {
  const double dy = a[0] - b[0], dx = a[1] - b[1];
  return 100.0 * std::sqrt(dy * dy + dx * dx);
}

TEST(ApexControl, ReachableTargetIsReachedToTolerance) {
  const models::AslipModel m(Table1(), Tol());
  ApexControlOptions o = Options(m, InnerMap::kApproximate);
  o.stop_cost = 1e-5;
  struct Case {
    double y, xd, th, c1, c2;
  };
  for (const Case& c : {Case{1.4, 2.0, 106, 0.02, -0.01}, Case{1.2, 1.0, 97, -0.03, 0.04},
                        Case{2.0, 2.6, 112, 0.0, 0.03}}) {
    Vec s(2), ustar(3);
    s << c.y, c.xd;
    ustar << c.th * kDeg, c.c1, c.c2;
    const models::MapResult r = m.MapApproximate(s, ustar);
    ASSERT_TRUE(r.status.ok()) << r.status.message;
    const Vec target = r.next;
    ApexController ctrl(o, target);
    ControllerState st = ctrl.Start(m, s);
    Vec u;
    DecisionInfo info;
    Status ds = ctrl.Decide(m, s, st, &u, &info);
    ASSERT_TRUE(ds.ok()) << ds.message << " evals " << info.iterations << " u0 "
                         << st.memory.transpose();
    const models::MapResult got = m.MapApproximate(s, u);
    ASSERT_TRUE(got.status.ok());
    EXPECT_LE(PercentDistance(got.next, target), o.stop_cost) << c.y << " " << c.xd;
    EXPECT_NEAR(info.cost, PercentDistance(got.next, target), 1e-9);
    EXPECT_GT(info.iterations, 3);
    EXPECT_LE(info.iterations, o.max_evals);
  }
}

TEST(ApexControl, NumericalInnerReachesNumericalTarget) {
  const models::AslipModel m(Table1(), Tol());
  ApexControlOptions o = Options(m, InnerMap::kNumerical);
  o.stop_cost = 1e-4;
  Vec s(2), ustar(3);
  s << 1.5, 1.8;
  ustar << 104 * kDeg, 0.01, 0.02;
  const models::MapResult r = m.MapNumerical(s, ustar);
  ASSERT_TRUE(r.status.ok());
  ApexController ctrl(o, r.next);
  ControllerState st = ctrl.Start(m, s);
  Vec u;
  ASSERT_TRUE(ctrl.Decide(m, s, st, &u, nullptr).ok());
  EXPECT_LE(PercentDistance(m.MapNumerical(s, u).next, r.next), o.stop_cost);
}

TEST(ApexControl, BoundsRespected) {
  const models::AslipModel m(Table1(), Tol());
  ApexControlOptions o = Options(m, InnerMap::kApproximate);
  o.lower << 95 * kDeg, -0.01, 0.0;
  o.upper << 100 * kDeg, 0.02, 0.005;
  // Targets far outside what one step can reach drive the search onto the bounds.
  for (double ty : {1.0, 3.0})
    for (double tx : {0.3, 4.0}) {
      Vec s(2), t(2);
      s << 1.5, 2.0;
      t << ty, tx;
      ApexController ctrl(o, t);
      ControllerState st = ctrl.Start(m, s);
      Vec u;
      ctrl.Decide(m, s, st, &u, nullptr);
      for (int i = 0; i < 3; ++i) {
        EXPECT_GE(u[i], o.lower[i]) << i;
        EXPECT_LE(u[i], o.upper[i]) << i;
      }
    }
}

// Closed loop on the numerical plant with the approximate inner map.
struct LoopRun {
  std::vector<Vec> apex, u;
  std::vector<int> iters;
};
LoopRun Loop(const models::AslipModel& m, const ApexController& c, Vec s, int n) {
  LoopRun r;
  ControllerState st = c.Start(m, s);
  r.apex.push_back(s);
  for (int k = 0; k < n; ++k) {
    st.step = k;
    Vec u;
    DecisionInfo info;
    if (!c.Decide(m, s, st, &u, &info).ok()) break;
    if (std::getenv("DBG"))
      std::printf("k %d s %g %g des %g %g u %g %g %g Jp %g ev %d\n", k, s[0], s[1], st.memory[2],
                  st.memory[3], u[0] / kDeg, u[1], u[2], info.cost, info.iterations);
    const models::MapResult mr = m.MapNumerical(s, u);
    if (!mr.status.ok()) break;
    s = mr.next;
    r.apex.push_back(s);
    r.u.push_back(u);
    r.iters.push_back(info.iterations);
  }
  return r;
}

TEST(AdaptiveApex, SigmaZeroIsOneStepControl) {
  const models::AslipModel m(Table1(), Tol());
  const ApexControlOptions o = Options(m, InnerMap::kApproximate);
  Vec s(2);
  s << 1.8, 1.6;
  const ApexController one(o, Vec());
  const ApexController ad0(o, Vec(), Vec::Zero(2));
  const LoopRun a = Loop(m, one, s, 5), b = Loop(m, ad0, s, 5);
  ASSERT_EQ(a.apex.size(), 6u);
  ASSERT_EQ(b.apex.size(), 6u);
  for (size_t k = 0; k < a.u.size(); ++k)
    for (int i = 0; i < 3; ++i) EXPECT_EQ(a.u[k][i], b.u[k][i]) << k << " " << i;
}

// A plant whose map is the approximate one plus a constant apex bias b: the inner model
// (MapView, approximate) does not know b. With the optimiser reaching the desired apex exactly,
// eqs. (15)-(16) give Delta_1 = b and Delta_n = (1 - sigma)^(n-1) b (geometric), while one-step
// control keeps Delta_n = b.
class BiasedAslip : public models::AslipModel {
 public:
  BiasedAslip(const models::AslipParams& p, Vec b) : AslipModel(p, Tol()), b_(std::move(b)) {}
  models::MapResult Map(const Vec& s, const Vec& u, models::Trajectory*) const override {
    models::MapResult r = MapApproximate(s, u);
    if (r.status.ok()) r.next += b_;
    return r;
  }

 private:
  Vec b_;
};

TEST(AdaptiveApex, BiasDecaysGeometricallyWithRateOneMinusSigma) {
  Vec b(2);
  b << 0.01, -0.03;
  const BiasedAslip m(Table1(), b);
  ApexControlOptions o = Options(m, InnerMap::kApproximate);
  o.stop_cost = 1e-6;
  Vec s(2);
  s << 1.8, 1.6;
  const double sigma = 0.6;
  const ApexController one(o, Vec()), ad(o, Vec(), Vec::Constant(2, sigma));
  ControllerState st1 = one.Start(m, s), st2 = ad.Start(m, s);
  Vec s1 = s, s2 = s;
  for (int n = 1; n <= 6; ++n) {
    Vec u1, u2;
    ASSERT_TRUE(one.Decide(m, s1, st1, &u1, nullptr).ok());
    ASSERT_TRUE(ad.Decide(m, s2, st2, &u2, nullptr).ok());
    s1 = m.Map(s1, u1, nullptr).next;
    s2 = m.Map(s2, u2, nullptr).next;
    const double f = std::pow(1.0 - sigma, n - 1);
    for (int c = 0; c < 2; ++c) {
      // Each decision reaches its desired apex to 1e-8 (stop_cost 1e-6 %); errors add up.
      EXPECT_NEAR(s1[c] - s[c], b[c], 1e-7) << n << " " << c;
      EXPECT_NEAR(s2[c] - s[c], f * b[c], 1e-7) << n << " " << c;
    }
  }
}

TEST(ApexControl, SeededRunsAreBitIdentical) {
  const models::AslipModel m(Table1(), Tol());
  const ApexControlOptions o = Options(m, InnerMap::kApproximate);
  Vec s(2);
  s << 1.3, 0.8;
  const ApexController c(o, Vec(), Vec::Constant(2, 0.8));
  const LoopRun a = Loop(m, c, s, 4), b = Loop(m, c, s, 4);
  ASSERT_EQ(a.apex.size(), b.apex.size());
  for (size_t k = 0; k < a.apex.size(); ++k)
    for (int i = 0; i < 2; ++i) EXPECT_EQ(a.apex[k][i], b.apex[k][i]);
  EXPECT_EQ(a.iters, b.iters);
}

}  // namespace
}  // namespace hopstab::control
