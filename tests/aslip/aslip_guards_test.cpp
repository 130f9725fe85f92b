// Active SLIP stance guards: the per-domain guard lists (a guard that cannot fire in a domain
// is left out), the batch GuardValues() against the one-guard GuardValue() and against the
// guard definitions of models/aslip.hpp written out here in polar form, and every failure
// reason a stance guard reports.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "aslip_fixtures.hpp"
#include "packages/aslip/aslip.hpp"

namespace hopstab::models {
namespace {
using aslip_test::Apex;
using aslip_test::In;
using aslip_test::kPi;
using aslip_test::Table1;
using S = AslipStance;

// The guards each domain must watch, from the header's table of guards: take-off, fell,
// backwards and the spring stop always; the bottom only before it; l_c arrival only while l_c
// moves; +l_act_max while tracking, held at it or rate-limited upward; -l_act_max likewise;
// the rate limits while tracking (entering) or rate-limited in their direction (catching up).
std::vector<int> Expected(int phase, int motion, S::Mode m) {
  std::vector<int> g = {S::kTakeOff, S::kFell, S::kBackwards, S::kBottom};
  if (phase == 0) g.push_back(S::kPhase);
  if (motion != 0) g.push_back(S::kLcArrive);
  if (m == S::kTrack || m == S::kPosHigh || m == S::kRateUp) g.push_back(S::kUpper);
  if (m == S::kTrack || m == S::kPosLow || m == S::kRateDown) g.push_back(S::kLower);
  if (m == S::kTrack || m == S::kRateUp) g.push_back(S::kRateP);
  if (m == S::kTrack || m == S::kRateDown) g.push_back(S::kRateN);
  return g;
}

TEST(AslipGuards, EachDomainListsTheGuardsThatCanFireThere) {
  const S st(Table1(), 0.03, -0.02);
  int n_track = 0;
  for (int phase = 0; phase < 2; ++phase)
    for (int motion = 0; motion < 3; ++motion)
      for (int mode = 0; mode < 5; ++mode) {
        const S::Mode m = static_cast<S::Mode>(mode);
        const int d = S::Domain(phase, motion, m);
        const std::vector<int> want = Expected(phase, motion, m);
        ASSERT_EQ(st.NumGuards(d), int(want.size())) << phase << motion << mode;
        for (int i = 0; i < st.NumGuards(d); ++i) {
          EXPECT_EQ(S::GlobalGuard(d, i), want[i]) << phase << motion << mode << " " << i;
          // Leaving a limit in the mode that holds it is a falling crossing; entering one,
          // the bottom (l' rising through 0) and the l_c arrival rise; the failures fall.
          const int g = want[i];
          const bool leaves =
              (g == S::kUpper && m == S::kPosHigh) || (g == S::kLower && m == S::kPosLow) ||
              (g == S::kRateP && m == S::kRateUp) || (g == S::kRateN && m == S::kRateDown);
          const bool falls = g <= S::kBottom || leaves;
          EXPECT_EQ(st.Direction(d, i),
                    falls ? hybrid::GuardDirection::kFalling : hybrid::GuardDirection::kRising)
              << phase << motion << mode << " " << g;
        }
        n_track += m == S::kTrack && phase == 0 && motion != 0;
      }
  EXPECT_EQ(n_track, 2);
}

// Guard values from the definitions, in polar coordinates (theta = atan2(y, x)).
double Definition(const AslipParams& p, double l_c1, double l_c2, int d, int g, const S::State& x) {
  const int phase = S::Phase(d), motion = S::Motion(d);
  const S::Mode m = S::ModeOf(d);
  const double l = std::hypot(x[S::kX], x[S::kY]);
  const double th = std::atan2(x[S::kY], x[S::kX]);
  const double ld = std::cos(th) * x[S::kXd] + std::sin(th) * x[S::kYd];
  const double thd = (std::cos(th) * x[S::kYd] - std::sin(th) * x[S::kXd]) / l;
  const double w2 = p.k / p.mass;
  const double l_nl = (p.g * std::sin(th) - l * thd * thd) / w2;       // eq. (4)
  const double v_nl = 3 * thd * (p.g * std::cos(th) + ld * thd) / w2;  // its rate
  const double v_c = motion == 0 ? 0.0 : (motion == 1 ? p.v_c : -p.v_c);
  const double l_cmd = l_nl + x[S::kLc], v_cmd = v_nl + v_c;
  double l_act = x[S::kLact];
  if (m == S::kTrack) l_act = l_cmd;
  if (m == S::kPosHigh) l_act = p.l_act_max;
  if (m == S::kPosLow) l_act = -p.l_act_max;
  const double target = phase == 0 ? l_c1 : l_c2;
  switch (g) {
    case S::kTakeOff:
      return p.k * (p.l0 + l_act - l);
    case S::kFell:
      return x[S::kY];
    case S::kBackwards:
      return x[S::kXd];
    case S::kBottom:
      return (p.l_k0 + l - p.l0 - l_act) - p.l_k_min;
    case S::kPhase:
      return ld;
    case S::kLcArrive:
      return motion == 1 ? x[S::kLc] - target : target - x[S::kLc];
    case S::kUpper:
      return (m == S::kRateUp ? x[S::kLact] : l_cmd) - p.l_act_max;
    case S::kLower:
      return -(m == S::kRateDown ? x[S::kLact] : l_cmd) - p.l_act_max;
    case S::kRateP:
      return m == S::kTrack ? v_cmd - p.v_act_max : l_cmd - x[S::kLact];
    default:
      return m == S::kTrack ? -v_cmd - p.v_act_max : x[S::kLact] - l_cmd;
  }
}

TEST(AslipGuards, BatchValuesAreTheSingleValuesAndTheDefinitions) {
  const AslipParams p = Table1();
  const double c1 = 0.03, c2 = -0.02;
  const S st(p, c1, c2);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ang(60 * kPi / 180, 130 * kPi / 180), len(0.6, 1.0),
      vel(-2.0, 2.0), act(-0.1, 0.1), lc(-0.05, 0.05);
  int n = 0;
  for (int k = 0; k < 40; ++k) {
    const double th = ang(rng), l = len(rng);
    const S::State x = {l * std::cos(th), l * std::sin(th), vel(rng), vel(rng),
                        act(rng),         lc(rng),          0.0};
    for (int d = 0; d < S::kNumDomains; ++d) {
      const double t = 0.01 * k;
      double v[16];
      st.GuardValues(d, t, x, v);
      for (int i = 0; i < st.NumGuards(d); ++i) {
        const double one = st.GuardValue(d, i, t, x);
        EXPECT_EQ(std::memcmp(&one, &v[i], sizeof one), 0) << d << " " << i;
        const double def = Definition(p, c1, c2, d, S::GlobalGuard(d, i), x);
        const double scale = S::GlobalGuard(d, i) == S::kTakeOff ? p.k : 1.0;
        EXPECT_NEAR(v[i], def, 1e-12 * scale) << d << " " << S::GlobalGuard(d, i);
        ++n;
      }
    }
  }
  EXPECT_GT(n, 40 * 30 * 6);
}

// Every failure a stance guard reports is still found (the other reasons are tested in
// aslip_model_test.cpp).
TEST(AslipGuards, StanceFailuresAreDetected) {
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = 1e-10;
  {
    const AslipModel m(Table1(), o);
    // A steep, fast landing compresses the spring to its stop.
    EXPECT_EQ(m.MapNumerical(Apex(1.2, 4.5), In(135, 0.05, -0.05)).status.code,
              Outcome::kBottomedOut);
    // Foot far ahead at low speed: thrown back (xdot falls through 0 in stance).
    EXPECT_EQ(m.MapNumerical(Apex(1.2, 0.3), In(140, 0, 0)).status.code, Outcome::kWentBackwards);
  }
  {
    // Without the cancellation (a passive leg), a leg landing almost flat behind the mass
    // at walking speed lets it fall to the ground.
    AslipParams p = Table1();
    p.pfl = false;
    const AslipModel m(p, o);
    EXPECT_EQ(m.MapNumerical(Apex(0.2, 0.05), In(10, 0, 0)).status.code, Outcome::kFell);
  }
}

}  // namespace
}  // namespace hopstab::models
