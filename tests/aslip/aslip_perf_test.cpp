// Timing of the apex maps (disabled by default; run with --gtest_also_run_disabled_tests
// --gtest_filter='*Perf*'). Prints medians; asserts nothing about the machine.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <vector>

#include "models/aslip.hpp"
#include "models/slip.hpp"

namespace hopstab::models {
namespace {
constexpr double kPi = 3.14159265358979323846;

// Thread CPU time (the machine is shared: wall time would count other people's builds).
double CpuMicros() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}
template <class F>
double MedianMicros(F&& f, int reps, int batch) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const double a = CpuMicros();
    for (int j = 0; j < batch; ++j) f();
    t.push_back((CpuMicros() - a) / batch);
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

TEST(AslipPerf, DISABLED_MedianMapTimes) {
  for (double tol : {1e-8, 1e-10}) {
    hybrid::IntegratorOptions o;
    o.rtol = o.atol = tol;
    SlipParams sp;
    sp.k = 20 * 80 * 9.81;
    sp.theta_td = 110 * kPi / 180;
    sp.l_min = 0.1;
    SlipModel slip(sp, o);
    AslipParams ap;
    ap.k = 20 * 80 * 9.81;
    ap.theta_td = 110 * kPi / 180;
    AslipModel aslip(ap, o);
    Vec s(2);
    s << 1.2, 2.0;
    Vec us(1);
    us << sp.theta_td;
    Vec u0(3), u1(3);
    u0 << ap.theta_td, 0.0, 0.0;
    u1 << ap.theta_td, 0.03, -0.02;
    volatile double sink = 0;
    long rs = 0, rn = 0;
    const double t_slip = MedianMicros(
        [&] {
          auto r = slip.Map(s, us);
          sink = sink + r.next[0];
          rs = r.rhs_evals;
        },
        200, 200);
    const double t_num0 = MedianMicros(
        [&] {
          auto r = aslip.MapNumerical(s, u0);
          sink = sink + r.next[0];
          rn = r.rhs_evals;
        },
        200, 200);
    const double t_num1 = MedianMicros(
        [&] {
          auto r = aslip.MapNumerical(s, u1);
          sink = sink + r.next[0];
        },
        200, 200);
    const double t_app0 = MedianMicros(
        [&] {
          auto r = aslip.MapApproximate(s, u0);
          sink = sink + r.next[0];
        },
        200, 1000);
    const double t_app1 = MedianMicros(
        [&] {
          auto r = aslip.MapApproximate(s, u1);
          sink = sink + r.next[0];
        },
        200, 1000);
    std::printf(
        "tol %g: slip %.2f us (%ld rhs) | aslip numerical l_c=0 %.2f us (%ld rhs), "
        "l_c=(0.03,-0.02) %.2f us | approximate %.3f us, %.3f us | ratio num/approx %.0f\n",
        tol, t_slip, rs, t_num0, rn, t_num1, t_app0, t_app1, t_num1 / t_app1);
  }
}

}  // namespace
}  // namespace hopstab::models
