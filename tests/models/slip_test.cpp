// Passive SLIP: invariants and an independent integration of the stance phase.
#include "packages/slip/slip.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hopstab::models {
namespace {

constexpr double kDeg = M_PI / 180.0;

SlipParams Params(double gamma = 20.0, double theta_deg = 110.0) {
  SlipParams p;
  p.mass = 80;
  p.l0 = 1;
  p.g = 9.81;
  p.k = gamma * p.mass * p.g / p.l0;
  p.theta_td = theta_deg * kDeg;
  p.l_min = 0.1;
  return p;
}

hybrid::IntegratorOptions Tight(double tol = 1e-12) {
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = tol;
  return o;
}

Vec Apex(double y, double xd) {
  Vec s(2);
  s << y, xd;
  return s;
}

TEST(Slip, EnergyConservedOverAHop) {
  SlipParams p = Params();
  SlipModel m(p, Tight());
  Trajectory traj;
  MapResult r = m.Map(Apex(1.2, 2.0), m.NominalInput(), &traj);
  ASSERT_TRUE(r.status.ok()) << OutcomeName(r.status.code);
  const double e_apex = p.mass * p.g * 1.2 + 0.5 * p.mass * 2.0 * 2.0;
  double worst = 0;
  for (size_t i = 0; i < traj.t.size(); ++i) {
    if (traj.domain[i] != 1) continue;  // stance samples
    SlipStance::State x = {traj.x[i][0], traj.x[i][1], traj.x[i][2], traj.x[i][3]};
    worst = std::max(worst, std::fabs(m.Energy(x) - e_apex) / e_apex);
  }
  EXPECT_GT(traj.t.size(), 10u);
  EXPECT_LT(worst, 1e-9);
  const double e_next = p.mass * p.g * r.next[0] + 0.5 * p.mass * r.next[1] * r.next[1];
  EXPECT_LT(std::fabs(e_next - e_apex) / e_apex, 1e-9);
}

// Independent reference: the polar equations (1)-(2) of Piovan & Byl, fixed-step RK4, with
// take-off located by bisection on the length of the last RK4 step.
struct Polar {
  double k_m, l0, g;
  std::array<double, 4> F(const std::array<double, 4>& s) const {
    const double l = s[0], th = s[1], ld = s[2], thd = s[3];
    return {ld, thd, -k_m * (l - l0) - g * std::sin(th) + l * thd * thd,
            -2 * ld / l * thd - g / l * std::cos(th)};
  }
  std::array<double, 4> Rk4(const std::array<double, 4>& s, double h) const {
    auto add = [](std::array<double, 4> a, const std::array<double, 4>& b, double c) {
      for (int i = 0; i < 4; ++i) a[i] += c * b[i];
      return a;
    };
    auto k1 = F(s), k2 = F(add(s, k1, h / 2)), k3 = F(add(s, k2, h / 2)), k4 = F(add(s, k3, h));
    std::array<double, 4> o = s;
    for (int i = 0; i < 4; ++i) o[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    return o;
  }
};

Vec ReferenceApex(const SlipParams& p, double y, double xd) {
  const double th = p.theta_td;
  const double ytd = p.l0 * std::sin(th);
  const double vy = -std::sqrt(2 * p.g * (y - ytd));
  // Cartesian velocity -> polar rates at the foot.
  const double x = p.l0 * std::cos(th);
  std::array<double, 4> s = {p.l0, th, (x * xd + ytd * vy) / p.l0,
                             (x * vy - ytd * xd) / (p.l0 * p.l0)};
  Polar P{p.k / p.mass, p.l0, p.g};
  const double h = 2e-5;
  bool compressed = false;
  for (int n = 0; n < 1000000; ++n) {
    auto next = P.Rk4(s, h);
    if (next[0] < p.l0) compressed = true;
    if (compressed && next[0] >= p.l0) {
      double lo = 0, hi = h;
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        (P.Rk4(s, mid)[0] < p.l0 ? lo : hi) = mid;
      }
      s = P.Rk4(s, hi);
      break;
    }
    s = next;
  }
  const double l = s[0], a = s[1], ld = s[2], ad = s[3];
  const double vx = ld * std::cos(a) - l * ad * std::sin(a);
  const double vyo = ld * std::sin(a) + l * ad * std::cos(a);
  return Apex(l * std::sin(a) + vyo * vyo / (2 * p.g), vx);
}

TEST(Slip, ApexMapMatchesIndependentPolarRk4) {
  for (auto [gamma, th, y, xd] :
       {std::tuple{20.0, 110.0, 1.2, 2.0}, {15.0, 105.0, 1.1, 3.0}, {30.0, 112.0, 1.3, 3.5}}) {
    SlipParams p = Params(gamma, th);
    SlipModel m(p, Tight());
    MapResult r = m.Map(Apex(y, xd), m.NominalInput());
    ASSERT_TRUE(r.status.ok()) << OutcomeName(r.status.code);
    Vec ref = ReferenceApex(p, y, xd);
    EXPECT_NEAR(r.next[0], ref[0], 1e-7) << "gamma " << gamma;
    EXPECT_NEAR(r.next[1], ref[1], 1e-7) << "gamma " << gamma;
  }
}

TEST(Slip, FailureReasons) {
  SlipModel m(Params(), Tight(1e-8));
  // Apex below the touch-down height l0 sin(110 deg) = 0.9397 m.
  EXPECT_EQ(m.Map(Apex(0.9, 2.0), m.NominalInput()).status.code, Outcome::kNoTouchdown);
  // Slow and with the foot far ahead: the mass is thrown back.
  Vec steep(1);
  steep << 130 * kDeg;
  EXPECT_EQ(m.Map(Apex(1.0, 0.5), steep).status.code, Outcome::kWentBackwards);
  // Negative forward speed at apex is a failure, not a silent result.
  EXPECT_EQ(m.Map(Apex(1.2, -1.0), m.NominalInput()).status.code, Outcome::kWentBackwards);
  // Non-finite input.
  EXPECT_EQ(m.Map(Apex(NAN, 1.0), m.NominalInput()).status.code, Outcome::kNonFinite);
}

TEST(Slip, VerticalHopReturnsToItsApex) {
  // theta_td = 90 deg, xdot = 0: a conservative vertical bounce returns exactly.
  SlipModel m(Params(20, 90), Tight());
  MapResult r = m.Map(Apex(1.2, 0.0), m.NominalInput());
  ASSERT_TRUE(r.status.ok());
  EXPECT_NEAR(r.next[0], 1.2, 1e-10);
  EXPECT_NEAR(r.next[1], 0.0, 1e-12);
}

}  // namespace
}  // namespace hopstab::models
