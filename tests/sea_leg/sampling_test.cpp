// Digital control as engine events: samples every sample_time, a command reaches the servo
// round(delay / sample_time) samples after the sample that computed it, and nothing moves the
// motor before that.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "packages/sea_leg/system.hpp"

namespace hopstab::sea_leg {
namespace {

// Steps the knee set-point from 1.0 to 1.3 rad at the first sample at or after t_step.
struct StepController : SampledController {
  double t_step = 0.0;
  std::vector<double> sample_times;
  MotorCommand Sample(const Sensors& s) override {
    sample_times.push_back(s.t);
    MotorCommand c;
    c.phi = {0.4, s.t >= t_step ? 1.3 : 1.0};
    return c;
  }
};

struct AppliedObserver {
  const RunContext* ctx;
  double t_change = -1.0;
  double phik_at_change = 0.0;
  template <class S>
  void Step(int, double, const S&) {}
  template <class S>
  void Event(int, int, double t, const S& x) {
    if (t_change < 0 && ctx->applied.phi[1] > 1.2) {
      t_change = t;
      phik_at_change = x[kPhiK];
    }
  }
};

void RunStep(double delay, double t_step, double* t_change, std::vector<double>* samples,
             double* phik) {
  SeaLegParams p;
  p.delay = delay;
  SeaLeg leg(p);
  StepController c;
  c.t_step = t_step;
  RunContext ctx;
  ctx.controller = &c;
  ctx.t_stop = 0.1;
  State x{};
  x[kY] = 1.0;  // high in the air: flight throughout
  x[kGh] = x[kPhiH] = 0.4;
  x[kGk] = x[kPhiK] = 1.0;
  MotorCommand hold;
  hold.phi = {0.4, 1.0};
  ctx.Start(leg, 0.0, hold, x);
  SeaLegSystem sys(leg, &ctx);
  AppliedObserver obs{&ctx};
  hybrid::IntegratorOptions o;
  const auto r = hybrid::Simulate(sys, kFlight, 0.0, x, o, obs);
  EXPECT_EQ(r.outcome, Outcome::kSectionReached) << r.t << " guard " << r.guard << " y " << r.x[kY];
  *t_change = obs.t_change;
  *samples = c.sample_times;
  *phik = obs.phik_at_change;
}

TEST(SeaLegSampling, SamplesFallOnTheGrid) {
  double t_change, phik;
  std::vector<double> s;
  RunStep(0.015, 0.02, &t_change, &s, &phik);
  ASSERT_GE(s.size(), 50u);
  for (size_t i = 0; i < s.size(); ++i) EXPECT_NEAR(s[i], 0.002 * double(i), 1e-12) << i;
}

TEST(SeaLegSampling, StepCommandArrivesAfterTheDelayRoundedToTheGrid) {
  // Command computed at the sample at 0.02 s (sample 10); 15 ms = 7.5 samples -> 8.
  for (auto [delay, samples] :
       {std::pair{0.015, 8}, std::pair{0.0149, 7}, std::pair{0.0, 0}, std::pair{0.0031, 2}}) {
    double t_change, phik;
    std::vector<double> s;
    RunStep(delay, 0.0195, &t_change, &s, &phik);
    EXPECT_NEAR(t_change, 0.002 * (10 + samples), 1e-12) << delay;
    // The motor has not moved before the command arrived (held at its set-point).
    EXPECT_NEAR(phik, 1.0, 1e-9) << delay;
  }
}

}  // namespace
}  // namespace hopstab::sea_leg
