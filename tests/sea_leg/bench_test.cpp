// Timing of one controlled jump (issue 13's budget: 1 ms at rtol 1e-8), not a correctness test:
//   ./build/tests/test_sea_leg --gtest_also_run_disabled_tests --gtest_filter='*Bench*'
// prints ms per jump, right-hand-side evaluations, engine events and steps per jump.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include "packages/sea_leg/hop.hpp"
#include "packages/sea_leg/model.hpp"

namespace hopstab::sea_leg {
namespace {

TEST(SeaLegBench, DISABLED_OneControlledJump) {
  SeaLegParams p;
  p.hip_d = 1.0;
  p.knee_d_loaded = 0.5;  // configs/sea_leg.ini
  if (std::getenv("SEA_NO_ENERGY")) p.track_energy = false;
  ControllerParams c;
  c.speed_matching = false;
  SeaLeg leg(p);
  HoppingController ctrl(leg, c, Estimates::Zero(c.profile_samples));
  State x = StartApex(leg, c, 0.1);
  hybrid::IntegratorOptions o;    // rtol = atol = 1e-8
  for (int j = 0; j < 10; ++j) {  // adapt first: time the converged hop
    const HopResult r = SimulateHop(leg, x, &ctrl, o);
    ASSERT_TRUE(r.status.ok());
    ctrl.Adapt();
    x = r.apex;
  }
  const int n = 200;
  long rhs = 0, events = 0, steps = 0;
  const std::clock_t c0 = std::clock();
  const auto t0 = std::chrono::steady_clock::now();
  for (int j = 0; j < n; ++j) {
    const HopResult r = SimulateHop(leg, x, &ctrl, o);
    rhs += r.rhs_evals;
    events += r.events;
    steps += r.steps;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // CPU time too: on the shared machine the wall time includes waiting for a core.
  const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf(
      "sea_leg one jump: %.3f ms wall, %.3f ms CPU, %ld rhs, %ld events, %ld steps per jump\n",
      1e3 * s / n, 1e3 * cpu / n, rhs / n, events / n, steps / n);
}

}  // namespace
}  // namespace hopstab::sea_leg
