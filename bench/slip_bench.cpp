// Benchmarks of the passive SLIP through the real code path (model -> engine), single thread.
// scripts/bench.sh runs them and the sweep benchmark; figures in docs/PERFORMANCE.md.
#include <benchmark/benchmark.h>

#include <cmath>

#include "packages/slip/slip.hpp"
#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"

namespace {
using hopstab::models::SlipModel;
using hopstab::models::SlipParams;
using hopstab::models::Vec;

SlipModel Model(double tol) {
  SlipParams p;
  p.k = 20 * p.mass * p.g / p.l0;  // gamma = 20
  p.theta_td = 110 * M_PI / 180;
  p.l_min = 0.1;
  hopstab::hybrid::IntegratorOptions o;
  o.rtol = o.atol = tol;
  return SlipModel(p, o);
}

// The reference case: gamma 20, apex y = 1.2 m, xdot = 2 m/s, theta_td = 110 deg.
void BM_SlipApexMap(benchmark::State& state) {
  const SlipModel m = Model(std::pow(10.0, -double(state.range(0))));
  Vec s(2);
  s << 1.2, 2.0;
  const Vec u = m.NominalInput();
  long rhs = 0;
  for (auto _ : state) {
    auto r = m.Map(s, u);
    rhs = r.rhs_evals;
    benchmark::DoNotOptimize(r.next.data());
  }
  state.counters["rhs_evals"] = double(rhs);
}
BENCHMARK(BM_SlipApexMap)
    ->Arg(8)
    ->Arg(10)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->ComputeStatistics("median", [](const std::vector<double>& v) {
      std::vector<double> c = v;
      std::nth_element(c.begin(), c.begin() + c.size() / 2, c.end());
      return c[c.size() / 2];
    });

// Fixed point (Newton, y pinned) + Jacobian + eigenvalues, from a guess 10 % off.
void BM_SlipFixedPointJacobianEigen(benchmark::State& state) {
  const SlipModel m = Model(1e-8);
  Vec s0(2);
  s0 << 1.2, 4.0;
  const Vec u = m.NominalInput();
  hopstab::poincare::NewtonOptions opt;
  opt.tol = 1e-9;  // consistent with rtol 1e-8 maps
  int iters = 0;
  for (auto _ : state) {
    auto fp = hopstab::poincare::FindFixedPoint(m, s0, u, m.DefaultPinned(), opt);
    auto j = hopstab::poincare::MapJacobian(m, fp.s, u, opt.fd_step);
    auto sp = hopstab::poincare::ComputeSpectrum(j.A, m.NeutralLeftVectors(fp.s, u));
    iters = fp.iterations;
    benchmark::DoNotOptimize(sp.lambda_max);
  }
  state.counters["newton_iterations"] = iters;
}
BENCHMARK(BM_SlipFixedPointJacobianEigen)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
