#include "packages/sea_leg/adaptation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "packages/sea_leg/model.hpp"

namespace hopstab::sea_leg {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Counter-based uniform draw in [0, 1) of (seed, point, jump): SplitMix64, so a point's
// terrain does not depend on threads or shards.
double Uniform(std::uint64_t seed, std::uint64_t point, std::uint64_t jump) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + point * 0xBF58476D1CE4E5B9ull + jump + 1;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * 0x1.0p-53;
}

// Linear interpolation of series (t, v) at time tq; NaN outside.
double At(const std::vector<double>& t, const std::vector<double>& v, double tq) {
  if (t.empty() || tq < t.front() || tq > t.back()) return kNaN;
  const auto it = std::lower_bound(t.begin(), t.end(), tq);
  const size_t j = static_cast<size_t>(it - t.begin());
  if (j == 0) return v[0];
  const double w = (tq - t[j - 1]) / (t[j] - t[j - 1]);
  return t[j] == t[j - 1] ? v[j] : v[j - 1] + w * (v[j] - v[j - 1]);
}
}  // namespace

const models::ParamSpecBinder<AdaptationOptions>& AdaptationOptions::Spec() {
  using P = AdaptationOptions;
  static const models::ParamSpecBinder<P> b = [] {
    models::ParamSpecBinder<P> s;
    s.Count(&P::n_jumps, "n_jumps", "recorded jumps").AtLeast(1).AtMost(10000);
    s.Count(&P::n_trace, "n_trace", "trace samples per jump (one per sample time)")
        .AtLeast(1)
        .AtMost(100000);
    s.Flag(&P::adapt, "adapt", "1: update the estimates (eq. 4) after each recorded jump");
    s.Count(&P::pre_adapt, "pre_adapt", "unrecorded adaptation jumps before the history")
        .AtLeast(0)
        .AtMost(10000);
    s.Real(&P::converge_tol, "converge_tol", "m", "|slip| below this counts as no slip").Above(0);
    s.Real(&P::settle_tol, "settle_tol", "m", "apex height within this of its final value")
        .Above(0);
    s.Real(&P::estimate_tol, "estimate_tol", "rad",
           "largest estimate change (eq. 4) below which the adaptation counts as converged")
        .Above(0);
    s.Real(&P::terrain, "terrain", "m", "ground height drawn per jump in [-terrain, terrain]")
        .AtLeast(0);
    s.Count(&P::disturb_jump, "disturb_jump", "recorded jump with a disturbed apex (-1: none)")
        .AtLeast(-1);
    s.Real(&P::disturb_dy, "disturb_dy", "m", "apex height change of the disturbance");
    return s;
  }();
  return b;
}

AdaptationAnalysis::AdaptationAnalysis(const AdaptationOptions& o) : o_(o) {
  const size_t n = static_cast<size_t>(o.n_jumps), m = static_cast<size_t>(o.n_trace);
  auto series = [&](const char* name, const char* unit, const char* doc) {
    fields_.push_back({name, unit, doc, {n}, {"jump"}});
  };
  auto trace = [&](const char* name, const char* unit, const char* doc) {
    fields_.push_back({name, unit, doc, {n, m}, {"jump", "sample"}});
  };
  fields_.push_back({"valid", "1", "recorded jumps completed", {}});
  series("apex_height", "m", "hip height at the apex after the jump");
  series("slip", "m", "foot x at the last lift-off minus at the first touch-down");
  series("peak_slip_speed", "m/s", "largest |x_fp'| while sliding");
  series("impact_ratio", "1", "Lambda_T / Lambda_N at touch-down (eq. 11)");
  series("sliding_impact", "1", "1: the touch-down impulse left the friction cone");
  series("estimate_change", "rad", "largest change of the estimate profiles (eq. 4)");
  series("step_time", "s", "apex to apex");
  series("stance_time", "s", "first touch-down to last lift-off");
  series("ground", "m", "true ground height of the jump");
  series("friction_ratio", "1",
         "largest |lambda_T| / lambda_N while the foot sticks with lambda_N above the weight");
  trace("foot_x", "m", "foot x from its touch-down position, every sample time from touch-down");
  trace("hip_motor", "rad", "hip motor angle phi_H, every sample time from touch-down");
  trace("knee_angle", "rad", "knee angle gamma_K, every sample time from the apex");
  trace("knee_rate", "rad/s", "knee rate gamma_K', every sample time from the apex");
  fields_.push_back({"jumps_to_converge",
                     "1",
                     "first recorded jump from which |slip| < converge_tol (NaN: never)",
                     {}});
  fields_.push_back({"max_slip_speed",
                     "m/s",
                     "largest peak slip speed before convergence (all jumps if never)",
                     {}});
  fields_.push_back({"estimate_jumps",
                     "1",
                     "first recorded jump from which the estimate change stays below "
                     "estimate_tol (NaN: never; Fig. 6a's convergence)",
                     {}});
  fields_.push_back({"total_slip", "m", "sum of |slip| over the recorded jumps", {}});
  fields_.push_back({"settle_jumps",
                     "1",
                     "first recorded jump from which the apex height stays within settle_tol of "
                     "the last one (NaN: never)",
                     {}});
  fields_.push_back({"recovery_jumps",
                     "1",
                     "jumps after the disturbance until the apex height is back within "
                     "settle_tol of the last undisturbed one (NaN: no disturbance or never)",
                     {}});
}

Status AdaptationAnalysis::Compute(const analyses::PointContext& ctx,
                                   const analyses::PointOutput& out) const {
  if (ctx.model_params == nullptr || ctx.integrator == nullptr || ctx.model.Name() != "sea_leg")
    return Status::Fail(Outcome::kInvalidPoint, "sea_leg_adaptation needs the sea_leg model");
  const SeaLegModelParams mp = SeaLegModelParams::Spec().Make(*ctx.model_params, "");
  // This point's options (grid axes over analysis keys apply here; the field shapes, from
  // n_jumps and n_trace, are the job's).
  AdaptationOptions o = AdaptationOptions::Spec().Make(ctx.params, "");
  o.n_jumps = o_.n_jumps;
  o.n_trace = o_.n_trace;
  const hybrid::IntegratorOptions& opt = *ctx.integrator;
  SeaLegParams lp = mp.leg();
  const double ts = lp.sample_time;
  SeaLeg nominal(lp);
  HoppingController ctrl(nominal, mp.controller(), Estimates::Zero(mp.profile_samples));
  State x = StartApex(nominal, mp.controller(), mp.start_clearance);
  for (int j = 0; j < o.pre_adapt; ++j) {
    const HopResult r = SimulateHop(nominal, x, &ctrl, opt);
    if (!r.status.ok()) return Status::Fail(r.status.code, "pre-adaptation: " + r.status.message);
    ctrl.Adapt();
    x = r.apex;
  }
  const size_t n = static_cast<size_t>(o.n_jumps), m = static_cast<size_t>(o.n_trace);
  std::vector<double> apex(n, kNaN), slip(n, kNaN), vmax(n, kNaN), change(n, kNaN);
  int valid = 0;
  Status st;
  for (int j = 0; j < o.n_jumps; ++j) {
    lp.ground_height =
        o.terrain > 0 ? o.terrain * (2.0 * Uniform(ctx.seed, ctx.point_index, j) - 1.0) : 0.0;
    if (j == o.disturb_jump) x[kY] += o.disturb_dy;
    // The controller is built on the nominal leg (it only reads lengths, g, sample time).
    const SeaLeg leg(lp);
    std::vector<double> t, xf, ph, gk, gkd;
    const HopResult r = SimulateHop(leg, x, &ctrl, opt, [&](int, double tt, const State& s) {
      t.push_back(tt);
      xf.push_back(leg.Foot(s[kY], s[kGh], s[kGk])[0]);
      ph.push_back(s[kPhiH]);
      gk.push_back(s[kGk]);
      gkd.push_back(s[kGkd]);
    });
    const size_t J = static_cast<size_t>(j);
    out["ground"][J] = lp.ground_height;
    out["impact_ratio"][J] = r.impact_lambda_t / r.impact_lambda_n;
    out["sliding_impact"][J] = r.touchdowns > 0 ? double(r.sliding_impact) : kNaN;
    for (size_t i = 0; i < m; ++i) {
      const double tk = ts * double(i);
      out["knee_angle"][J * m + i] = At(t, gk, tk);
      out["knee_rate"][J * m + i] = At(t, gkd, tk);
      if (std::isfinite(r.td_time)) {
        const double x0 = At(t, xf, r.td_time);
        const double tq = r.td_time + tk;
        const bool on_ground = !std::isfinite(r.stance_time) || tq <= r.td_time + r.stance_time;
        out["foot_x"][J * m + i] = on_ground ? At(t, xf, tq) - x0 : kNaN;
        out["hip_motor"][J * m + i] = At(t, ph, tq);
      }
    }
    if (!r.status.ok()) {
      st = Status::Fail(r.status.code, "jump " + std::to_string(j) + ": " + r.status.message);
      break;
    }
    apex[J] = r.apex[kY];
    slip[J] = r.slip_distance;
    vmax[J] = r.peak_slip_speed;
    out["apex_height"][J] = r.apex[kY];
    out["slip"][J] = r.slip_distance;
    out["peak_slip_speed"][J] = r.peak_slip_speed;
    out["step_time"][J] = r.step_time;
    out["stance_time"][J] = r.stance_time;
    change[J] = o.adapt ? ctrl.Adapt() : 0.0;
    out["estimate_change"][J] = change[J];
    out["friction_ratio"][J] = r.peak_friction_ratio;
    x = r.apex;
    ++valid;
  }
  out["valid"].Set(valid);
  // Summaries over the valid jumps.
  const size_t v = static_cast<size_t>(valid);
  double conv = kNaN;
  for (size_t j = v; j-- > 0;) {
    if (!(std::fabs(slip[j]) < o.converge_tol)) break;
    conv = double(j);
  }
  double vm = 0.0, total = 0.0;
  const size_t until = std::isfinite(conv) ? static_cast<size_t>(conv) : v;
  for (size_t j = 0; j < v; ++j) {
    if (j < until || until == 0) vm = std::max(vm, vmax[j]);
    total += std::fabs(slip[j]);
  }
  out["jumps_to_converge"].Set(conv);
  double est_conv = kNaN;
  for (size_t j = v; j-- > 0;) {
    if (!(change[j] < o.estimate_tol)) break;
    est_conv = double(j) + 1.0;  // the jump after the last large change
  }
  out["estimate_jumps"].Set(est_conv);
  out["max_slip_speed"].Set(v > 0 ? vm : kNaN);
  out["total_slip"].Set(v > 0 ? total : kNaN);
  double settle = kNaN;
  for (size_t j = v; v > 0 && j-- > 0;) {
    if (!(std::fabs(apex[j] - apex[v - 1]) < o.settle_tol)) break;
    settle = double(j);
  }
  out["settle_jumps"].Set(settle);
  double rec = kNaN;
  if (o.disturb_jump >= 1 && o.disturb_jump < valid) {
    const double ref = apex[static_cast<size_t>(o.disturb_jump) - 1];
    for (size_t j = static_cast<size_t>(o.disturb_jump); j < v; ++j)
      if (std::fabs(apex[j] - ref) < o.settle_tol) {
        rec = double(j - static_cast<size_t>(o.disturb_jump)) + 1.0;
        break;
      }
  }
  out["recovery_jumps"].Set(rec);
  return st;
}

analyses::AnalysisEntry AdaptationAnalysis::Entry() {
  return {"sea_leg_adaptation",
          "series-elastic leg: successive jumps with the adaptive open-loop controller, slip, "
          "apex and estimate histories, foot/hip/knee traces (Hutter et al., Figs. 5-8)",
          [](const models::ModelEntry&) { return AdaptationOptions::Spec().Table(); },
          [](const ParamSet& base, const models::Model&, const std::string& file) {
            return std::unique_ptr<analyses::Analysis>(
                new AdaptationAnalysis(AdaptationOptions::Spec().Make(base, file)));
          }};
}

}  // namespace hopstab::sea_leg
