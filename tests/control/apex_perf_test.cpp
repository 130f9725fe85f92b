// Decision time of one-step apex control (sec. V-A; the paper: 0.05 s per decision in MATLAB).
// Disabled by default; run with
//   test_control --gtest_also_run_disabled_tests --gtest_filter='*Perf*'
// Prints thread-CPU time per decision over a seeded pool of states and targets; asserts nothing
// about the machine.
#include <gtest/gtest.h>

#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include "control/apex_control.hpp"
#include "packages/aslip/aslip.hpp"

namespace hopstab::control {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

TEST(ApexPerf, DISABLED_DecisionsPerSecond) {
  models::AslipParams p;
  p.k = 20 * p.mass * p.g / p.l0;
  p.theta_td = 103 * kDeg;
  hybrid::IntegratorOptions io;
  io.rtol = io.atol = 1e-8;
  const models::AslipModel m(p, io);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uy(1.2, 2.2), ux(0.8, 2.6);
  std::vector<Vec> states;
  for (int i = 0; i < 200; ++i) {
    Vec s(2);
    s << uy(rng), ux(rng);
    states.push_back(s);
  }
  for (InnerMap inner : {InnerMap::kApproximate, InnerMap::kNumerical}) {
    ApexControlOptions o;
    o.inner = inner;
    o.lower = Vec(3);
    o.upper = Vec(3);
    o.lower << 85 * kDeg, -0.05, -0.05;
    o.upper << 170 * kDeg, 0.05, 0.05;
    o.scale = Vec::Ones(2);
    const ApexController c(o, Vec());  // target = the apex itself (steady-state hopping)
    const int n = inner == InnerMap::kApproximate ? 200 : 50;
    long evals = 0;
    int ok = 0;
    const double t0 = CpuSeconds();
    for (int i = 0; i < n; ++i) {
      ControllerState st = c.Start(m, states[i]);
      Vec u;
      DecisionInfo info;
      ok += c.Decide(m, states[i], st, &u, &info).ok();
      evals += info.iterations;
    }
    const double dt = (CpuSeconds() - t0) / n;
    std::printf(
        "inner %s: %d decisions (%d ok), %.3g ms/decision, %.0f decisions/s, %.1f "
        "evaluations/decision, paper 0.05 s -> %.0fx\n",
        inner == InnerMap::kApproximate ? "approximate" : "numerical", n, ok, dt * 1e3, 1.0 / dt,
        double(evals) / n, 0.05 / dt);
  }
}

}  // namespace
}  // namespace hopstab::control
