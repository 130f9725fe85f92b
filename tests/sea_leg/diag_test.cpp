// Diagnostic timeline of one adapted jump (not a correctness test):
//   ./build/tests/test_sea_leg --gtest_also_run_disabled_tests --gtest_filter='*Diag*'
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "packages/sea_leg/hop.hpp"
#include "packages/sea_leg/model.hpp"

namespace hopstab::sea_leg {
namespace {

double Env(const char* k, double d) {
  const char* v = std::getenv(k);
  return v ? std::atof(v) : d;
}

TEST(SeaLegDiag, DISABLED_Timeline) {
  SeaLegParams p;
  p.hip_d = Env("HIP_D", 1.0);
  p.knee_d_loaded = Env("KNEE_DL", p.knee_d_loaded);
  ControllerParams c;
  c.speed_matching = Env("THREE", 0) > 0;
  c.omega_knee = Env("OMK", 5);
  c.phi_k_takeoff = Env("PHIK_TO", c.phi_k_takeoff);
  c.epsilon = Env("EPS", c.epsilon);
  p.tau_max = Env("TAU_MAX", p.tau_max);
  SeaLeg leg(p);
  HoppingController ctrl(leg, c, Estimates::Zero(c.profile_samples));
  State x = StartApex(leg, c, 0.1);
  hybrid::IntegratorOptions o;
  const int nj = static_cast<int>(Env("JUMPS", 12));
  for (int j = 0; j < nj; ++j) {
    const HopResult r = SimulateHop(leg, x, &ctrl, o);
    ASSERT_TRUE(r.status.ok());
    std::printf(
        "jump %d apex %.4f td %.4f stance %.4f step %.4f eq7 %.4f tfl %.4f tsp %.4f imp %.4f lt "
        "%.3f ln %.3f\n",
        j, r.apex[kY], r.td_time, r.stance_time, r.step_time, ctrl.takeoff_time(),
        ctrl.expected_flight(), ctrl.speed_phase_start(), r.impact_loss, r.impact_lambda_t,
        r.impact_lambda_n);
    ctrl.Adapt();
    x = r.apex;
  }
  double last = -1;
  SimulateHop(leg, x, &ctrl, o, [&](int d, double t, const State& s) {
    if (t - last < 0.004) return;
    last = t;
    Terms tm;
    leg.Evaluate(s, &tm);
    std::printf(
        "t %.3f d %d ph %d y %.4f yd %.3f gh %.3f gk %.3f phH %.3f phK %.3f omK %.2f dK %.3f dH "
        "%.4f tauK %.2f\n",
        t, d, ctrl.phase(), s[kY], s[kYd], s[kGh], s[kGk], s[kPhiH], s[kPhiK], s[kOmK],
        s[kGk] - s[kPhiK], s[kGh] - s[kPhiH], tm.tau_k);
  });
}

}  // namespace
}  // namespace hopstab::sea_leg

namespace hopstab::sea_leg {
namespace {

// Which estimate drives the slow apex creep: eq. (4) on both profiles, on the knee only (hip
// estimate held at zero) or on the hip only.
TEST(SeaLegDiag, DISABLED_WhichEstimate) {
  SeaLegParams p;
  p.hip_d = 1.0;
  p.knee_d_loaded = 0.5;
  ControllerParams c;
  c.speed_matching = Env("THREE", 0) > 0;
  const double k = Env("K", 0.6);
  SeaLeg leg(p);
  hybrid::IntegratorOptions o;
  for (int mode = 0; mode < 3; ++mode) {
    Estimates est = Estimates::Zero(c.profile_samples);
    State x = StartApex(leg, c, 0.1);
    std::printf("mode %d (%s):", mode, mode == 0 ? "both" : mode == 1 ? "knee only" : "hip only");
    for (int j = 0; j < 14; ++j) {
      HoppingController ctrl(leg, c, est);
      const HopResult r = SimulateHop(leg, x, &ctrl, o);
      ASSERT_TRUE(r.status.ok());
      const Estimates m = ctrl.Measurement();
      for (int i = 0; i < c.profile_samples; ++i) {
        if (mode != 2) est.knee[i] = (1 - k) * est.knee[i] + k * m.knee[i];
        if (mode != 1) est.hip[i] = (1 - k) * est.hip[i] + k * m.hip[i];
      }
      std::printf(" %.4f(%.1f)", r.apex[kY], 1e3 * r.slip_distance);
      x = r.apex;
    }
    std::printf("\n");
  }
}

}  // namespace
}  // namespace hopstab::sea_leg

namespace hopstab::sea_leg {
namespace {

// The paper's start: estimates from "a simplified adaptation without actuator dynamics", then
// the adaptation on the full leg.
TEST(SeaLegDiag, DISABLED_IdealStart) {
  SeaLegParams p;
  p.hip_d = 1.0;
  p.knee_d_loaded = 0.5;
  SeaLegParams q = p;
  q.motor_lag = Env("LAG", 0.002);
  q.tau_max = 1e3;
  q.omega_max = 1e3;
  q.motor_kp = Env("KP", 250);
  ControllerParams c;
  c.speed_matching = Env("THREE", 0) > 0;
  SeaLeg leg(p), ideal(q);
  hybrid::IntegratorOptions o;
  HoppingController pre(ideal, c, Estimates::Zero(c.profile_samples));
  State x = StartApex(ideal, c, 0.1);
  std::printf("ideal:");
  for (int j = 0; j < static_cast<int>(Env("PRE", 10)); ++j) {
    const HopResult r = SimulateHop(ideal, x, &pre, o);
    ASSERT_TRUE(r.status.ok()) << r.status.message;
    pre.Adapt();
    std::printf(" %.4f(%.1f)", r.apex[kY], 1e3 * r.slip_distance);
    x = r.apex;
  }
  std::printf("\nfull:");
  HoppingController ctrl(leg, c, pre.estimates());
  x = StartApex(leg, c, 0.1);
  for (int j = 0; j < 12; ++j) {
    const HopResult r = SimulateHop(leg, x, &ctrl, o);
    ASSERT_TRUE(r.status.ok());
    const double ch = ctrl.Adapt();
    std::printf(" %.4f(%.1f,%.3f)", r.apex[kY], 1e3 * r.slip_distance, ch);
    x = r.apex;
  }
  std::printf("\n");
}

}  // namespace
}  // namespace hopstab::sea_leg
