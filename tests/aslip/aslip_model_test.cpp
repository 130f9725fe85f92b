// Active SLIP, numerical map: physical laws (energy bookkeeping), reduction to the passive
// SLIP, the exact leg-length solution (eqs. (5)-(6)) along the integrated trajectory, exact
// saturation, failure reasons.
#include <gtest/gtest.h>

#include <cmath>

#include "aslip_fixtures.hpp"
#include "packages/aslip/aslip.hpp"
#include "packages/slip/slip.hpp"

namespace hopstab::models {
namespace {
using aslip_test::Apex;
using aslip_test::In;
using aslip_test::kPi;
using aslip_test::Table1;

hybrid::IntegratorOptions Tight() {
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = 1e-11;
  return o;
}

// Energy bookkeeping: the apex energy change equals the actuator work (integrated power
// F v_act plus the touch-down pre-compression), with and without saturation.
TEST(AslipModel, ActuatorWorkEqualsApexEnergyChange) {
  for (double vmax : {1.0, 0.45}) {
    for (double lmax : {0.1, 0.06}) {
      AslipParams p = Table1();
      p.v_act_max = vmax;
      p.l_act_max = lmax;
      AslipModel m(p, Tight());
      int n_sat = 0;
      for (double c1 : {-0.05, 0.0, 0.03, 0.05})
        for (double c2 : {-0.05, 0.0, 0.02, 0.05}) {
          const MapResult r = m.MapNumerical(Apex(1.4, 2.0), In(103, c1, c2));
          ASSERT_TRUE(r.status.ok()) << OutcomeName(r.status.code) << " " << c1 << " " << c2;
          const double e0 = p.mass * (p.g * 1.4 + 0.5 * 2.0 * 2.0);
          const double e1 = p.mass * (p.g * r.next[0] + 0.5 * r.next[1] * r.next[1]);
          EXPECT_NEAR(e1 - e0, r.extras[AslipModel::kActuatorWork], 1e-6 * e0)
              << c1 << " " << c2 << " vmax " << vmax << " lmax " << lmax;
          n_sat += r.extras[AslipModel::kSaturated] > 0;
        }
      if (vmax < 1.0 || lmax < 0.1) {
        EXPECT_GT(n_sat, 0) << "the limited cases must saturate";
      }
    }
  }
}

// With the feedback off and l_c = 0 the actuator is idle: the passive SLIP of slip.hpp.
TEST(AslipModel, IdleActuatorIsThePassiveSlip) {
  AslipParams p = Table1();
  p.pfl = false;
  AslipModel a(p, Tight());
  SlipParams sp;
  sp.mass = p.mass;
  sp.l0 = p.l0;
  sp.g = p.g;
  sp.k = p.k;
  sp.l_min = 0.0;
  SlipModel s(sp, Tight());
  for (double th : {95.0, 103.0, 115.0})
    for (double xd : {1.0, 2.0, 3.0}) {
      Vec us(1);
      us << th * kPi / 180;
      const MapResult ra = a.MapNumerical(Apex(1.3, xd), In(th, 0, 0));
      const MapResult rs = s.Map(Apex(1.3, xd), us);
      if (rs.status.ok() && rs.next[0] < p.l0) {
        // No room to swing the leg (sec. II-A): a failure for the active SLIP model only.
        EXPECT_EQ(ra.status.code, Outcome::kApexTooLow);
        continue;
      }
      ASSERT_EQ(ra.status.ok(), rs.status.ok()) << th << " " << xd;
      if (!rs.status.ok()) continue;
      EXPECT_NEAR(ra.next[0], rs.next[0], 1e-8);
      EXPECT_NEAR(ra.next[1], rs.next[1], 1e-8);
      EXPECT_NEAR(ra.extras[AslipModel::kStepLength], rs.extras[SlipModel::kStepLength], 1e-8);
      EXPECT_NEAR(ra.extras[AslipModel::kStanceTime], rs.extras[SlipModel::kStanceTime], 1e-8);
      EXPECT_NEAR(ra.extras[AslipModel::kActuatorWork], 0.0, 1e-9);
      EXPECT_EQ(a.NeutralLeftVectors(Apex(1.3, xd), In(th, 0, 0)).size(), 1u);
    }
}

// Eqs. (5)-(6) are exact while unsaturated: the integrated leg length follows the closed
// form, propagated here segment by segment in the paper's (a, beta) form with the
// amplitude taken as hypot (the paper's a = (l - r)/cos(beta) is 0/0 at touch-down).
TEST(AslipModel, LegLengthFollowsEqs5And6SegmentBySegment) {
  AslipParams p = Table1();
  p.v_c = 0.3;  // slow enough that l_c is still moving at the bottom for l_c1 = 0.05
  AslipModel m(p, Tight());
  const double w = std::sqrt(p.k / p.mass);
  for (auto [c1, c2] : {std::pair{0.05, -0.05}, {-0.02, 0.04}, {0.0, 0.03}, {0.01, 0.01}}) {
    Trajectory tr;
    const MapResult r = m.MapNumerical(Apex(1.4, 2.0), In(103, c1, c2), &tr);
    ASSERT_TRUE(r.status.ok());
    ASSERT_EQ(r.extras[AslipModel::kSaturated], 0.0);
    const double t_fall = r.extras[AslipModel::kTdTime];
    const double t_b = r.extras[AslipModel::kBottomTime];
    // Segment switch times and the actuator law l_c(t) (Fig. 4).
    const double t1 = std::fabs(c1) / p.v_c;
    const double lc_b = t_b < t1 ? std::copysign(p.v_c * t_b, c1) : c1;
    const double t2 = t_b + std::fabs(c2 - lc_b) / p.v_c;
    struct Seg {
      double t0, c0, v;
    };
    std::vector<Seg> segs;
    segs.push_back({0.0, 0.0, c1 == 0 ? 0.0 : std::copysign(p.v_c, c1)});
    if (t1 < t_b) segs.push_back({t1, c1, 0.0});
    segs.push_back({t_b, lc_b, c2 == lc_b ? 0.0 : std::copysign(p.v_c, c2 - lc_b)});
    segs.push_back({t2, c2, 0.0});
    // Initial values at touch-down: l = l0, l' from the flight velocity.
    const double th = 103 * kPi / 180, ytd = std::sin(th), ydtd = -p.g * t_fall;
    double l = p.l0, ld = std::cos(th) * 2.0 + ytd * ydtd;
    size_t si = 0;
    double r_c = 0, a = 0, beta = 0;
    auto start = [&](const Seg& s) {
      r_c = p.l0 + s.c0;
      const double A = l - r_c, B = (ld - s.v) / w;
      beta = std::atan2(-B, A);  // eq. (5) / (6)
      a = std::hypot(A, B);
    };
    start(segs[0]);
    double max_err = 0;
    int n = 0;
    for (size_t i = 0; i < tr.t.size(); ++i) {
      if (tr.domain[i] < 1 || tr.domain[i] > 30) continue;
      const double t = tr.t[i] - t_fall;
      while (si + 1 < segs.size() && t > segs[si + 1].t0) {
        const double tau = segs[si + 1].t0 - segs[si].t0;
        const double lp = r_c + segs[si].v * tau + a * std::cos(w * tau + beta);
        const double ldp = segs[si].v - a * w * std::sin(w * tau + beta);
        l = lp;
        ld = ldp;
        ++si;
        start(segs[si]);
      }
      const double tau = t - segs[si].t0;
      const double l_closed = r_c + segs[si].v * tau + a * std::cos(w * tau + beta);
      max_err = std::max(max_err, std::fabs(l_closed - std::hypot(tr.x[i][0], tr.x[i][1])));
      ++n;
    }
    EXPECT_GT(n, 20);
    EXPECT_LT(max_err, 1e-8) << c1 << " " << c2;
  }
}

// The l_nl term is eq. (4) at touch-down.
TEST(AslipModel, TouchDownPrecompressionIsEq4) {
  AslipParams p = Table1();
  AslipModel m(p, Tight());
  const MapResult r = m.MapNumerical(Apex(1.4, 2.0), In(103, 0, 0));
  const double th = 103 * kPi / 180;
  const double x = std::cos(th), y = std::sin(th), xd = 2.0;
  const double yd = -std::sqrt(2 * p.g * (1.4 - y));
  const double thd = x * yd - y * xd;  // l0 = 1
  EXPECT_NEAR(r.extras[AslipModel::kLnlTd], p.mass / p.k * (p.g * y - thd * thd), 1e-12);
}

// Saturation at touch-down: l_act_max just below and just above l_nl,TD gives a flag on one
// side only and a next apex continuous across the threshold.
TEST(AslipModel, SaturationAtTouchDownIsContinuous) {
  AslipParams p = Table1();
  const MapResult r0 = AslipModel(p, Tight()).MapNumerical(Apex(1.4, 2.0), In(103, 0, 0));
  const double lnl = r0.extras[AslipModel::kLnlTd];
  ASSERT_GT(lnl, 0.0);
  const double d = 1e-7;
  p.l_act_max = lnl * (1 - d);
  const MapResult lo = AslipModel(p, Tight()).MapNumerical(Apex(1.4, 2.0), In(103, 0, 0));
  ASSERT_TRUE(lo.status.ok());
  EXPECT_EQ(lo.extras[AslipModel::kSaturated], 1.0);
  EXPECT_NEAR(lo.extras[AslipModel::kMaxLact], p.l_act_max, 1e-12);
  p.l_act_max = lnl * (1 + d);
  const MapResult hi = AslipModel(p, Tight()).MapNumerical(Apex(1.4, 2.0), In(103, 0, 0));
  ASSERT_TRUE(hi.status.ok());
  EXPECT_NEAR(lo.next[0], hi.next[0], 1e-5);
  EXPECT_NEAR(lo.next[1], hi.next[1], 1e-5);
}

// A rate limit hit exactly at the phase switch: with the feedback term off, l_c1 = 0 and
// l_c2 > 0 the commanded rate is 0 while the leg shortens and jumps to v_c at the bottom.
// With v_act_max straddling v_c the map is continuous and only the lower limit saturates,
// once, and the saturated step lasts until l_act catches up with l_c.
TEST(AslipModel, RateLimitAtPhaseSwitchIsContinuous) {
  AslipParams p = Table1();
  p.pfl = false;
  const double d = 1e-7;
  p.v_act_max = p.v_c * (1 - d);
  const MapResult lo = AslipModel(p, Tight()).MapNumerical(Apex(1.4, 2.0), In(103, 0.0, 0.05));
  p.v_act_max = p.v_c * (1 + d);
  const MapResult hi = AslipModel(p, Tight()).MapNumerical(Apex(1.4, 2.0), In(103, 0.0, 0.05));
  ASSERT_TRUE(lo.status.ok());
  ASSERT_TRUE(hi.status.ok());
  EXPECT_EQ(lo.extras[AslipModel::kSaturated], 1.0);
  EXPECT_EQ(lo.extras[AslipModel::kSatEvents], 1.0);
  EXPECT_EQ(hi.extras[AslipModel::kSaturated], 0.0);
  EXPECT_NEAR(lo.next[0], hi.next[0], 1e-6);
  EXPECT_NEAR(lo.next[1], hi.next[1], 1e-6);
  // A clearly lower limit: a different, still energy-consistent step.
  p.v_act_max = 0.5 * p.v_c;
  const MapResult slow = AslipModel(p, Tight()).MapNumerical(Apex(1.4, 2.0), In(103, 0.0, 0.05));
  ASSERT_TRUE(slow.status.ok());
  EXPECT_LT(slow.extras[AslipModel::kActuatorWork], hi.extras[AslipModel::kActuatorWork]);
  EXPECT_NEAR(slow.extras[AslipModel::kMaxVact], 0.5 * p.v_c, 1e-12);
}

// A spring that would pull at touch-down (l_nl,TD < 0: fast, steep landing) fails by default;
// with td_tension = allow eq. (3) is integrated as it stands, and the bookkeeping still holds
// (the pre-extension energy k l_nl,TD^2 / 2 is counted like a pre-compression).
TEST(AslipModel, TensionAtTouchDown) {
  AslipParams p = Table1();
  const Vec s = Apex(1.4, 2.0), u = In(150, 0, 0.02);
  const MapResult f = AslipModel(p, Tight()).MapNumerical(s, u);
  EXPECT_EQ(f.status.code, Outcome::kActuatorLimit);
  ASSERT_LT(f.extras[AslipModel::kLnlTd], 0.0);
  p.td_tension = true;
  p.l_act_max = p.v_act_max = 1e3;  // no saturation: compare with the closed form too
  AslipModel m(p, Tight());
  const MapResult r = m.MapNumerical(s, u);
  if (r.status.ok()) {
    const double e0 = p.mass * (p.g * 1.4 + 0.5 * 2.0 * 2.0);
    const double e1 = p.mass * (p.g * r.next[0] + 0.5 * r.next[1] * r.next[1]);
    EXPECT_NEAR(e1 - e0, r.extras[AslipModel::kActuatorWork], 1e-6 * e0);
  } else {
    // Not a failure of the touch-down check.
    EXPECT_NE(r.status.code, Outcome::kActuatorLimit);
  }
  // Such landings are steep: allowed to pull, they fail for physical reasons instead.
  int n_neg = 0;
  for (double th = 140; th <= 170; th += 10)
    for (double xd : {1.0, 2.0, 4.0}) {
      const MapResult q = m.MapNumerical(Apex(2.0, xd), In(th, 0, 0.03));
      if (q.extras[AslipModel::kLnlTd] >= 0) continue;
      ++n_neg;
      EXPECT_NE(q.status.code, Outcome::kActuatorLimit) << th << " " << xd;
    }
  EXPECT_GT(n_neg, 5);
}

TEST(AslipModel, FailureReasons) {
  AslipModel m(Table1(), Tight());
  EXPECT_EQ(m.MapNumerical(Apex(1.4, 2.0), In(103, 0.06, 0)).status.code, Outcome::kInvalidPoint);
  EXPECT_EQ(m.MapNumerical(Apex(0.9, 2.0), In(103, 0, 0)).status.code, Outcome::kNoTouchdown);
  // Foot far ahead at low speed: the mass is thrown back.
  EXPECT_EQ(m.MapNumerical(Apex(1.2, 0.3), In(140, 0, 0)).status.code, Outcome::kWentBackwards);
  // Removing energy from a low apex leaves no room to swing the leg.
  const MapResult r = m.MapNumerical(Apex(1.05, 1.0), In(95, 0.0, -0.05));
  EXPECT_EQ(r.status.code, Outcome::kApexTooLow);
  // Every ok step has its next apex above l0.
  for (double y : {1.02, 1.1, 1.3})
    for (double c2 : {-0.05, 0.0}) {
      const MapResult q = m.MapNumerical(Apex(y, 1.5), In(100, 0, c2));
      if (q.status.ok()) {
        EXPECT_GE(q.next[0], 1.0);
      }
    }
}

}  // namespace
}  // namespace hopstab::models
