#include "packages/aslip/aslip_error.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>

#include "analyses/field_writer.hpp"
#include "common/errors.hpp"
#include "packages/aslip/aslip.hpp"

namespace hopstab::analyses {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::uint64_t Mix(std::uint64_t x) {  // SplitMix64 finaliser
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
// Uniform in [0, 1) for (seed, point, sample, stream).
double Uniform(std::uint64_t seed, std::uint64_t point, std::uint64_t sample, int stream) {
  const std::uint64_t h = Mix(Mix(Mix(seed) ^ point) ^ (sample * 8 + stream));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}
double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}
double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}
}  // namespace

const ParamSpecBinder<AslipErrorOptions>& AslipErrorOptions::Spec() {
  using O = AslipErrorOptions;
  static const ParamSpecBinder<O> s = [] {
    ParamSpecBinder<O> b;
    b.Count(&O::samples, "samples", "random initial conditions per point").AtLeast(1).AtMost(1e8);
    b.Real(&O::y_min, "y_min", "m", "lowest initial apex height").Above(0);
    b.Real(&O::y_max, "y_max", "m", "highest initial apex height").Above(0);
    b.Real(&O::xdot_min, "xdot_min", "m/s", "lowest initial apex speed").Above(0);
    b.Real(&O::xdot_max, "xdot_max", "m/s", "highest initial apex speed").Above(0);
    b.Real(&O::theta_min, "theta_min", "rad", "lowest touch-down angle").AtLeast(0).AtMost(kPi);
    b.Real(&O::theta_max, "theta_max", "rad", "highest touch-down angle").AtLeast(0).AtMost(kPi);
    b.Real(&O::l_c_min, "l_c_min", "m", "lowest l_c1, l_c2").AtMost(kInf);
    b.Real(&O::l_c_max, "l_c_max", "m", "highest l_c1, l_c2").AtMost(kInf);
    b.Real(&O::tau, "tau", "s", "time scale of PE_xdot, eq. (13)").Above(0);
    return b;
  }();
  return s;
}

const ParamTable& AslipErrorOptions::Table() {
  static const ParamTable t = Spec().Table();
  return t;
}

AslipErrorOptions AslipErrorOptions::FromParams(const ParamSet& p) { return Spec().Make(p, ""); }

AslipErrorAnalysis::AslipErrorAnalysis(const AslipErrorOptions& o) : o_(o) {
  auto f = [this](const std::string& n, const std::string& u, const std::string& d) {
    fields_.push_back({n, u, d, {}});
  };
  f("n_samples", "1", "initial conditions drawn");
  f("n_ok", "1", "samples where both maps succeed");
  f("n_fail_numerical", "1", "samples where the numerical map fails");
  f("n_fail_approx", "1", "samples where only the approximate map fails");
  f("n_saturated", "1", "ok samples whose numerical stance saturated the actuator");
  for (const char* s : {"mean", "std", "median"})
    for (const char* c : {"x", "y", "xdot"})
      f(std::string(s) + "_pe_" + c, "%", std::string(s) + " of PE_" + c + ", eq. (13)");
  f("n_unsat", "1", "ok samples without saturation");
  for (const char* c : {"x", "y", "xdot"})
    f(std::string("mean_pe_") + c + "_unsat", "%",
      std::string("mean of PE_") + c + " over unsaturated samples");
  // CPU times vary between runs: stored under /timings, outside the result's identity.
  auto timing = [this](const std::string& n, const std::string& u, const std::string& d) {
    fields_.push_back({n, u, d, {}, {}, {}, true});
  };
  timing("time_approx", "s", "mean thread CPU time per approximate map");
  timing("time_numerical", "s", "mean thread CPU time per numerical map");
  timing("speed_ratio", "1", "time_numerical / time_approx");
}

Status AslipErrorAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  // The package's own analysis: the maps through the capability, l0 from the point's
  // parameters (the package registry pairs this analysis with the aslip model only).
  const models::ApproximateStanceMap* m = ctx.model.AsApproximateStanceMap();
  if (!m || !ctx.model_params)
    return Status::Fail(Outcome::kInvalidPoint, "aslip_error needs the aslip model");
  const double l0 = models::AslipParams::FromParams(*ctx.model_params, "").l0;
  const int n = o_.samples;
  std::vector<models::Vec> s(n, models::Vec(2)), u(n, models::Vec(3));
  for (int i = 0; i < n; ++i) {
    auto r = [&](int k) { return Uniform(ctx.seed, ctx.point_index, i, k); };
    s[i] << o_.y_min + (o_.y_max - o_.y_min) * r(0),
        o_.xdot_min + (o_.xdot_max - o_.xdot_min) * r(1);
    u[i] << o_.theta_min + (o_.theta_max - o_.theta_min) * r(2),
        o_.l_c_min + (o_.l_c_max - o_.l_c_min) * r(3),
        o_.l_c_min + (o_.l_c_max - o_.l_c_min) * r(4);
  }
  std::vector<models::MapResult> ra(n), rn(n);
  double t0 = CpuSeconds();
  for (int i = 0; i < n; ++i) ra[i] = m->MapApproximate(s[i], u[i]);
  const double t_app = (CpuSeconds() - t0) / n;
  t0 = CpuSeconds();
  for (int i = 0; i < n; ++i) rn[i] = m->MapNumerical(s[i], u[i]);
  const double t_num = (CpuSeconds() - t0) / n;

  std::vector<double> pe[3], pe_unsat[3];
  int n_fail_num = 0, n_fail_app = 0, n_sat = 0;
  for (int i = 0; i < n; ++i) {
    if (!rn[i].status.ok()) {
      ++n_fail_num;
      continue;
    }
    if (!ra[i].status.ok()) {
      ++n_fail_app;
      continue;
    }
    const double e[3] = {100.0 * std::fabs(rn[i].step_length - ra[i].step_length) / l0,
                         100.0 * std::fabs(rn[i].next[0] - ra[i].next[0]) / l0,
                         100.0 * std::fabs(rn[i].next[1] - ra[i].next[1]) * o_.tau / l0};
    const bool sat = rn[i].extras[models::AslipModel::kSaturated] > 0;
    n_sat += sat;
    for (int k = 0; k < 3; ++k) {
      pe[k].push_back(e[k]);
      if (!sat) pe_unsat[k].push_back(e[k]);
    }
  }
  if (pe[0].empty()) return Status::Fail(Outcome::kNoApex, "no sample succeeded");
  FieldWriter w(fields_, out);
  w.Scalar(n);
  w.Scalar(static_cast<double>(pe[0].size()));
  w.Scalar(n_fail_num);
  w.Scalar(n_fail_app);
  w.Scalar(n_sat);
  auto mean = [](const std::vector<double>& v) {
    double a = 0;
    for (double x : v) a += x;
    return v.empty() ? std::numeric_limits<double>::quiet_NaN() : a / v.size();
  };
  auto sd = [&](const std::vector<double>& v) {
    const double mu = mean(v);
    double a = 0;
    for (double x : v) a += (x - mu) * (x - mu);
    return v.size() < 2 ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(a / (v.size() - 1));
  };
  for (int k = 0; k < 3; ++k) w.Scalar(mean(pe[k]));
  for (int k = 0; k < 3; ++k) w.Scalar(sd(pe[k]));
  for (int k = 0; k < 3; ++k) w.Scalar(Median(pe[k]));
  w.Scalar(static_cast<double>(pe_unsat[0].size()));
  for (int k = 0; k < 3; ++k) w.Scalar(mean(pe_unsat[k]));
  w.Scalar(t_app);
  w.Scalar(t_num);
  w.Scalar(t_num / t_app);
  w.Done();
  return Status::Ok();
}

AnalysisEntry AslipErrorAnalysis::Entry() {
  return {"aslip_error",
          "active SLIP: approximate vs numerical stance map over random samples (eq. 13), "
          "and the time per map of both",
          [](const models::ModelEntry&) { return AslipErrorOptions::Table(); },
          [](const ParamSet& base, const models::Model&, const std::string&) {
            return std::unique_ptr<Analysis>(
                new AslipErrorAnalysis(AslipErrorOptions::FromParams(base)));
          }};
}

}  // namespace hopstab::analyses
