// Timing of the apex maps (disabled by default; run with --gtest_also_run_disabled_tests
// --gtest_filter='*Perf*'). Prints medians; asserts nothing about the machine.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <vector>

#include "packages/aslip/aslip.hpp"
#include "packages/slip/slip.hpp"

namespace hopstab::models {
namespace {
constexpr double kPi = 3.14159265358979323846;

// Thread CPU time (the machine is shared: wall time would count other people's builds).
double CpuMicros() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}
double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

// One round = one batch of each map in turn (interleaved, so that a change in the machine's
// load hits all of them alike); per map the median over rounds of the time per call, and
// per ratio the median (and quartiles) over rounds of the ratio within the round.
struct Timed {
  std::vector<std::vector<double>> t;  // [map][round] us per call
};
template <class... F>
Timed Interleaved(int rounds, const std::vector<int>& batch, F&&... f) {
  Timed r;
  r.t.resize(sizeof...(F));
  for (int i = 0; i < rounds; ++i) {
    int k = 0;
    (
        [&](auto& g) {
          const double a = CpuMicros();
          for (int j = 0; j < batch[k]; ++j) g();
          r.t[k].push_back((CpuMicros() - a) / batch[k]);
          ++k;
        }(f),
        ...);
  }
  return r;
}
std::vector<double> Ratios(const Timed& r, int a, int b) {
  std::vector<double> q;
  for (size_t i = 0; i < r.t[a].size(); ++i) q.push_back(r.t[a][i] / r.t[b][i]);
  return q;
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
    long rs = 0, rn0 = 0, rn1 = 0;
    const Timed r = Interleaved(
        400, {100, 100, 100, 500, 500},
        [&] {
          auto q = slip.Map(s, us);
          sink = sink + q.next[0];
          rs = q.rhs_evals;
        },
        [&] {
          auto q = aslip.MapNumerical(s, u0);
          sink = sink + q.next[0];
          rn0 = q.rhs_evals;
        },
        [&] {
          auto q = aslip.MapNumerical(s, u1);
          sink = sink + q.next[0];
          rn1 = q.rhs_evals;
        },
        [&] {
          auto q = aslip.MapApproximate(s, u0);
          sink = sink + q.next[0];
        },
        [&] {
          auto q = aslip.MapApproximate(s, u1);
          sink = sink + q.next[0];
        });
    const std::vector<double> q0 = Ratios(r, 1, 0), q1 = Ratios(r, 2, 0);
    std::printf(
        "tol %g: slip %.2f us (%ld rhs) | aslip numerical l_c=0 %.2f us (%ld rhs), "
        "l_c=(0.03,-0.02) %.2f us (%ld rhs) | approximate %.3f us, %.3f us\n"
        "  numerical / slip: l_c=0 %.2f (quartiles %.2f-%.2f), l_c=(0.03,-0.02) %.2f "
        "(%.2f-%.2f) | numerical / approximate %.1f\n",
        tol, Median(r.t[0]), rs, Median(r.t[1]), rn0, Median(r.t[2]), rn1, Median(r.t[3]),
        Median(r.t[4]), Median(q0), Quantile(q0, 0.25), Quantile(q0, 0.75), Median(q1),
        Quantile(q1, 0.25), Quantile(q1, 0.75), Median(Ratios(r, 2, 4)));
  }
}

// The approximate map's two angle solutions (approx_angle = first_order / linear, issue 14)
// and the numerical map, interleaved as above.
TEST(AslipPerf, DISABLED_LinearAngleMapTimes) {
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = 1e-8;
  AslipParams ap;
  ap.k = 20 * 80 * 9.81;
  ap.theta_td = 110 * kPi / 180;
  AslipParams al = ap;
  al.approx_angle = 1;
  AslipModel first(ap, o), lin(al, o);
  Vec s(2);
  s << 1.2, 2.0;
  Vec u1(3);
  u1 << ap.theta_td, 0.03, -0.02;
  volatile double sink = 0;
  const Timed r = Interleaved(
      400, {500, 500, 100}, [&] { sink = sink + first.MapApproximate(s, u1).next[0]; },
      [&] { sink = sink + lin.MapApproximate(s, u1).next[0]; },
      [&] { sink = sink + first.MapNumerical(s, u1).next[0]; });
  const std::vector<double> q = Ratios(r, 1, 0), qn = Ratios(r, 2, 1);
  std::printf(
      "l_c=(0.03,-0.02): approximate first_order %.3f us, linear (%d steps) %.3f us, numerical "
      "%.2f us | linear / first_order %.2f (quartiles %.2f-%.2f) | numerical / linear %.1f\n",
      Median(r.t[0]), al.approx_angle_steps, Median(r.t[1]), Median(r.t[2]), Median(q),
      Quantile(q, 0.25), Quantile(q, 0.75), Median(qn));
}

}  // namespace
}  // namespace hopstab::models
