// Decision time of the l_c2 re-plan of sec. VI-A (the paper: 0.01 s on average in MATLAB): the
// one-step problem of eq. (14) with theta_td and l_c1 fixed and only l_c2 free, from a seeded
// pool of apex states and targets, approximate and numerical inner maps. Disabled by default;
// run with
//   test_control --gtest_also_run_disabled_tests --gtest_filter='*ReplanPerf*'
// Prints thread-CPU time per re-plan; asserts nothing about the machine.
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
  return double(ts.tv_sec) + double(ts.tv_nsec) * 1e-9;
}

// The model with every input but `free_` fixed to `u_` (a one-input view of the map).
class LastInput : public models::Model {
 public:
  LastInput(const models::Model& m, Vec u, int free) : m_(m), u_(std::move(u)), free_(free) {
    in_ = {m.Inputs()[size_t(free)]};
  }
  const std::string& Name() const override { return m_.Name(); }
  const std::vector<models::Component>& State() const override { return m_.State(); }
  const std::vector<models::Component>& Inputs() const override { return in_; }
  const std::vector<models::Component>& Extras() const override { return m_.Extras(); }
  Vec NominalInput() const override { return u_.segment(free_, 1); }
  models::MapResult Map(const Vec& s, const Vec& u, models::Trajectory* traj) const override {
    Vec full = u_;
    full[free_] = u[0];
    return m_.Map(s, full, traj);
  }

 private:
  const models::Model& m_;
  Vec u_;
  int free_;
  std::vector<models::Component> in_;
};

TEST(ReplanPerf, DISABLED_LcTwoReplanTime) {
  models::AslipParams p;
  p.k = 20 * p.mass * p.g / p.l0;
  p.theta_td = 103 * kDeg;
  hybrid::IntegratorOptions io;
  io.rtol = io.atol = 1e-8;
  const models::AslipModel m(p, io);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uy(1.2, 2.2), ux(0.8, 2.6), uth(95, 110), ul(-0.04, 0.04);
  for (InnerMap inner : {InnerMap::kApproximate, InnerMap::kNumerical}) {
    ApexControlOptions o;
    o.inner = inner;
    o.lower = Vec::Constant(1, -0.05);
    o.upper = Vec::Constant(1, 0.05);
    o.scale = Vec::Ones(2);
    const MapView view(m, inner);
    const int n = inner == InnerMap::kApproximate ? 400 : 100;
    long evals = 0;
    int ok = 0;
    double t = 0;
    for (int i = 0; i < n; ++i) {
      Vec s(2), u(3);
      s << uy(rng), ux(rng);
      u << uth(rng) * kDeg, ul(rng), 0.0;
      const LastInput one(view, u, 2);
      const double c0 = CpuSeconds();
      ApexSolution sol;
      ok += SolveApex(one, s, s, Vec::Zero(1), o, &sol).ok();
      t += CpuSeconds() - c0;
      evals += sol.evals;
    }
    std::printf(
        "l_c2 re-plan, inner %s: %d re-plans (%d ok), %.3g ms each, %.1f evaluations, paper "
        "0.01 s -> %.0fx\n",
        inner == InnerMap::kApproximate ? "approximate" : "numerical", n, ok, t / n * 1e3,
        double(evals) / n, 0.01 / (t / n));
  }
}

}  // namespace
}  // namespace hopstab::control
