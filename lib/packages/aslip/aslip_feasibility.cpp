#include "packages/aslip/aslip_feasibility.hpp"

#include <cmath>
#include <limits>

#include "common/errors.hpp"
#include "packages/aslip/aslip.hpp"

namespace hopstab::analyses {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using models::AslipModel;
}  // namespace

const ParamSpecBinder<AslipFeasibilityOptions>& AslipFeasibilityOptions::Spec() {
  using O = AslipFeasibilityOptions;
  static const ParamSpecBinder<O> s = [] {
    ParamSpecBinder<O> b;
    b.Real(&O::l_nl_max, "l_nl_max", "m", "allocation of |l_nl| (Fig. 7a: 0.05 l0)")
        .Above(0)
        .AtMost(kInf);
    b.Real(&O::v_nl_max, "v_nl_max", "m/s", "allocation of |v_nl| (Fig. 7a: 0.5 l0/tau)")
        .Above(0)
        .AtMost(kInf);
    b.Real(&O::theta_lo, "theta_lo", "rad", "scan start for theta_td").Above(0).Below(kPi);
    b.Real(&O::theta_hi, "theta_hi", "rad", "scan end for theta_td").Above(0).Below(kPi);
    b.Count(&O::scan, "scan", "scan intervals over [theta_lo, theta_hi]").AtLeast(2).AtMost(1e6);
    b.Real(&O::theta_tol, "theta_tol", "rad", "bisection bracket tolerance").Above(0);
    b.Count(&O::max_iter, "max_iter", "bisection iteration cap").AtLeast(1).AtMost(1e6);
    return b;
  }();
  return s;
}

const ParamTable& AslipFeasibilityOptions::Table() {
  static const ParamTable t = Spec().Table();
  return t;
}

AslipFeasibilityOptions AslipFeasibilityOptions::FromParams(const ParamSet& p) {
  return Spec().Make(p, "");
}

AslipFeasibilityAnalysis::AslipFeasibilityAnalysis(const AslipFeasibilityOptions& o) : o_(o) {
  fields_ = {
      {"feasible", "1", "1 if the symmetric jump fits the allocation", {}},
      {"found", "1", "1 if a symmetric touch-down angle was found", {}},
      {"theta_td_sym", "rad", "touch-down angle of the symmetric jump", {}},
      {"max_l_nl", "m", "max |l_nl| over its stance", {}},
      {"max_v_nl", "m/s", "max |v_nl| over its stance", {}},
      {"min_l_k", "m", "minimum spring length over its stance", {}},
      {"next_y", "m", "next apex height", {}},
      {"next_xdot", "m/s", "next apex speed", {}},
  };
}

Status AslipFeasibilityAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  const models::Vec s = InitialState(m, ctx.params);
  models::Vec u(3);
  // Asymmetry theta_to + theta_td - pi (NaN when the stance does not reach take-off).
  auto asym = [&](double th, models::MapResult* keep) {
    u << th, 0.0, 0.0;
    models::MapResult r = m.Map(s, u);
    const double v = r.extras[AslipModel::kThetaTo] + th - kPi;
    if (keep) *keep = std::move(r);
    return v;
  };
  double a = kNaN, fa = kNaN, b = kNaN, fb = kNaN;
  double prev_t = o_.theta_lo, prev_f = asym(prev_t, nullptr);
  for (int i = 1; i <= o_.scan; ++i) {
    const double t = o_.theta_lo + (o_.theta_hi - o_.theta_lo) * i / o_.scan;
    const double f = asym(t, nullptr);
    if (std::isfinite(prev_f) && std::isfinite(f) && (prev_f < 0) != (f < 0)) {
      a = prev_t, fa = prev_f, b = t, fb = f;
      break;
    }
    prev_t = t;
    prev_f = f;
  }
  out["feasible"].Set(0.0);
  out["found"].Set(0.0);
  if (!std::isfinite(a)) return Status::Ok();  // no symmetric jump: infeasible (data)
  for (int it = 0; it < o_.max_iter && b - a > o_.theta_tol; ++it) {
    const double c = 0.5 * (a + b);
    const double fc = asym(c, nullptr);
    if (!std::isfinite(fc)) break;
    if ((fc < 0) == (fa < 0)) {
      a = c;
      fa = fc;
    } else {
      b = c;
      fb = fc;
    }
  }
  (void)fb;
  models::MapResult r;
  const double th = 0.5 * (a + b);
  asym(th, &r);
  const double l_nl = r.extras[AslipModel::kMaxLnl], v_nl = r.extras[AslipModel::kMaxVnl];
  out["found"].Set(1.0);
  out["theta_td_sym"].Set(th);
  out["max_l_nl"].Set(l_nl);
  out["max_v_nl"].Set(v_nl);
  out["min_l_k"].Set(r.extras[AslipModel::kMinLk]);
  if (r.status.ok()) {
    out["next_y"].Set(r.next[AslipModel::kY]);
    out["next_xdot"].Set(r.next[AslipModel::kXdot]);
  }
  out["feasible"].Set(r.status.ok() && l_nl <= o_.l_nl_max && v_nl <= o_.v_nl_max ? 1.0 : 0.0);
  return Status::Ok();
}

AnalysisEntry AslipFeasibilityAnalysis::Entry() {
  return {"aslip_feasibility",
          "active SLIP: symmetric jump within an allocation of l_nl and v_nl (Fig. 7)",
          [](const models::ModelEntry& e) {
            ParamTable t = StateKeys(e);
            for (const ParamSpec& p : AslipFeasibilityOptions::Table()) t.push_back(p);
            return t;
          },
          [](const ParamSet& base, const models::Model&, const std::string&) {
            return std::unique_ptr<Analysis>(
                new AslipFeasibilityAnalysis(AslipFeasibilityOptions::FromParams(base)));
          }};
}

}  // namespace hopstab::analyses
