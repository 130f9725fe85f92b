// TSLIP timings for docs/performance/tslip.md: one apex-to-apex map, and one fixed point +
// Jacobian + eigenvalues (the per-point work of the Fig. 2 stability map).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>

#include "packages/tslip/tslip.hpp"
#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"
#include "poincare/return_map.hpp"

namespace {
using namespace hopstab;

models::TslipModel Make(double tol) {
  models::TslipParams p;
  p.k = 10 * p.mass * p.g / p.l0;
  p.mu = 0.5;
  p.r_vpp = 0.08;
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = tol;
  return models::TslipModel(p, o);
}

void BM_TslipMap(benchmark::State& st) {
  const models::TslipModel m = Make(std::pow(10.0, -double(st.range(0))));
  models::Vec s(4);
  s << 1.125, 80 * M_PI / 180, 0.5, 0.2;  // a perturbed apex (trunk and speed off nominal)
  const models::Vec u = m.NominalInput();
  long rhs = 0;
  for (auto _ : st) {
    models::MapResult r = m.Map(s, u);
    benchmark::DoNotOptimize(r.next);
    rhs = r.rhs_evals;
  }
  st.counters["rhs"] = double(rhs);
}
BENCHMARK(BM_TslipMap)->Arg(8)->Arg(10)->Unit(benchmark::kMicrosecond);

// Args: -log10(tol), Jacobian method (0 = auto: exact variational Jacobians, the default;
// 1 = central/forward differences, the method before issue 17). The reported Jacobian is the
// one the stability analysis stores: Newton's exact one at s*, or central differences.
void BM_TslipFixedPointJacobianEig(benchmark::State& st) {
  const models::TslipModel m = Make(std::pow(10.0, -double(st.range(0))));
  models::Vec s(4);
  s << 1.125, M_PI / 2, 0.0, 0.0;
  // Arg 3: start at the symmetric fixed point (0 Newton iterations, as before issue 17), or
  // from a perturbed guess (trunk, speed and trunk rate off; the case of a grid point).
  if (st.range(2) == 1) s << 1.125, M_PI / 2 + 0.05, 0.1, 0.1;
  const models::Vec u = m.NominalInput();
  poincare::NewtonOptions no;
  no.jacobian = poincare::JacobianMethod(int(st.range(1)));
  double lambda = 0.0;
  int iters = 0;
  for (auto _ : st) {
    poincare::FixedPointResult fp = poincare::FindFixedPoint(m, s, u, m.DefaultPinned(), no);
    poincare::JacobianResult jr;
    if (fp.jacobian.size() > 0) {
      jr.A = fp.jacobian;
    } else {
      jr = poincare::MapJacobian(m, fp.s, u, no.fd_step, false, no.jacobian);
    }
    poincare::Spectrum sp = poincare::ComputeSpectrum(jr.A, m.NeutralLeftVectors(fp.s, u));
    lambda = sp.lambda_max;
    benchmark::DoNotOptimize(&lambda);  // (the non-const overload on a double garbled it)
    iters = fp.iterations;
  }
  char label[64];
  std::snprintf(label, sizeof label, "lambda_max=%.15g newton_it=%d", lambda, iters);
  st.SetLabel(label);
}
BENCHMARK(BM_TslipFixedPointJacobianEig)
    ->ArgsProduct({{8, 10}, {0, 1}, {0, 1}})
    ->ArgNames({"tol", "fd", "guess"})
    ->Unit(benchmark::kMicrosecond);

// One map with its exact Jacobian (the per-iteration cost of exact Newton).
void BM_TslipMapWithJacobian(benchmark::State& st) {
  const models::TslipModel m = Make(std::pow(10.0, -double(st.range(0))));
  models::Vec s(4);
  s << 1.125, 80 * M_PI / 180, 0.5, 0.2;
  const models::Vec u = m.NominalInput();
  models::Mat A;
  for (auto _ : st) {
    models::MapResult r = m.MapWithJacobian(s, u, &A, nullptr);
    benchmark::DoNotOptimize(r.next);
  }
}
BENCHMARK(BM_TslipMapWithJacobian)->Arg(8)->Arg(10)->Unit(benchmark::kMicrosecond);

}  // namespace
BENCHMARK_MAIN();
