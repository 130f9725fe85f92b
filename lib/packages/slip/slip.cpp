#include "packages/slip/slip.hpp"

#include <cmath>
#include <limits>

#include "common/errors.hpp"
#include "hybrid/sensitivity.hpp"

namespace hopstab::models {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

const ParamSpecBinder<SlipParams>& SlipParams::Spec() {
  static const ParamSpecBinder<SlipParams> b = [] {
    ParamSpecBinder<SlipParams> s;
    s.Real(&SlipParams::mass, "mass", "kg", "point mass M").Above(0);
    s.Real(&SlipParams::l0, "l0", "m", "leg rest length").Above(0);
    s.Real(&SlipParams::g, "g", "m/s^2", "gravitational acceleration").Above(0);
    s.Derived("gamma", "1", "relative stiffness k l0 / (M g)").Above(0).OrElse("k");
    s.Real(&SlipParams::k, "k", "N/m", "leg stiffness").Above(0).OrElse("gamma");
    s.Real(&SlipParams::theta_td, "theta_td", "rad",
           "touch-down leg angle from the +x axis (110 deg = foot ahead of the mass)")
        .Above(0)
        .Below(kPi);
    s.Derived("l_min_frac", "1", "leg bottoms out below this fraction of l0")
        .Default(0.1)
        .AtLeast(0)
        .Below(1);
    // k from gamma when gamma is given; the leg's stop as a length (the table checks the pair).
    s.Derive([](SlipParams& p, const ParamSet& v, const std::string&) {
      if (!v.IsExplicit("k")) p.k = v.Get("gamma") * p.mass * p.g / p.l0;
      p.l_min = v.Get("l_min_frac") * p.l0;
    });
    return s;
  }();
  return b;
}

SlipModel::SlipModel(const SlipParams& p, const hybrid::IntegratorOptions& opt)
    : p_(p), opt_(opt), stance_(p) {}

const ModelInfo& SlipModel::Describe() {
  static const ModelInfo i = {
      "slip",
      "passive SLIP (Piovan & Byl, sec. II-A)",
      {{"y", "m", "apex height"}, {"xdot", "m/s", "forward speed at apex"}},
      {{"theta_td", "rad", "touch-down leg angle"}},
      {
          {"td_x", "m", "mass x from the foot at touch-down"},
          {"td_y", "m", "height at touch-down"},
          {"td_ydot", "m/s", "vertical velocity at touch-down"},
          {"to_x", "m", "mass x from the foot at take-off"},
          {"to_y", "m", "height at take-off"},
          {"to_xdot", "m/s", "forward velocity at take-off"},
          {"to_ydot", "m/s", "vertical velocity at take-off"},
          {"theta_to", "rad", "take-off leg angle"},
      },
      unsigned(StandardOutput::kStepTime) | unsigned(StandardOutput::kTdTime) |
          unsigned(StandardOutput::kStanceTime) | unsigned(StandardOutput::kStepLength),
      Capability::kFootPlacement,
  };
  return i;
}
Vec SlipModel::NominalInput() const { return Vec::Constant(1, p_.theta_td); }

double SlipModel::Energy(const SlipStance::State& x) const {
  const double r = std::hypot(x[0], x[1]);
  const double v2 = x[2] * x[2] + x[3] * x[3];
  return 0.5 * p_.mass * v2 + p_.mass * p_.g * x[1] + 0.5 * p_.k * (p_.l0 - r) * (p_.l0 - r);
}

std::vector<Vec> SlipModel::NeutralLeftVectors(const Vec& s, const Vec&) const {
  Vec w(2);
  w << p_.g, s[kXdot];  // gradient of the apex energy per unit mass, g y + xdot^2 / 2
  return {w};
}

namespace {
// Records engine steps into a Trajectory (time offset to the start of the map).
struct TrajectoryRecorder {
  Trajectory* traj;
  double t_offset;
  void Step(int domain, double t, const SlipStance::State& x) {
    traj->t.push_back(t + t_offset);
    traj->x.push_back({x[0], x[1], x[2], x[3]});
    traj->domain.push_back(domain + 1);
  }
  void Event(int, int, double, const SlipStance::State&) {}
};
}  // namespace

MapResult SlipModel::Map(const Vec& s, const Vec& u, Trajectory* traj) const {
  return MapImpl(s, u, traj, nullptr);
}

MapResult SlipModel::MapWithJacobian(const Vec& s, const Vec& u, Mat* dFds, Mat* dFdu) const {
  double jac[6];
  MapResult r = MapImpl(s, u, nullptr, jac);
  if (!r.status.ok()) return r;
  *dFds = Mat(2, 2);
  *dFds << jac[0], jac[1], jac[3], jac[4];
  if (dFdu) {
    *dFdu = Mat(2, 1);
    *dFdu << jac[2], jac[5];
  }
  return r;
}

MapResult SlipModel::MapImpl(const Vec& s, const Vec& u, Trajectory* traj, double* jac) const {
  MapResult r;
  r.extras.assign(kNumExtras, kNaN);
  const double y = s[kY], xd = s[kXdot], th = u[0];
  const double g = p_.g;
  if (!std::isfinite(y) || !std::isfinite(xd) || !std::isfinite(th)) {
    r.status = Status::Fail(Outcome::kNonFinite, "non-finite apex state or input");
    return r;
  }
  if (xd < 0) {
    r.status = Status::Fail(Outcome::kWentBackwards, "negative forward speed at apex");
    return r;
  }
  // Ballistic fall from the apex to touch-down height l0 sin(theta_td).
  const double y_td = p_.l0 * std::sin(th);
  if (y <= y_td) {
    r.status = Status::Fail(Outcome::kNoTouchdown, "apex below touch-down height");
    return r;
  }
  const double t_fall = std::sqrt(2.0 * (y - y_td) / g);
  SlipStance::State x0 = {p_.l0 * std::cos(th), y_td, xd, -g * t_fall};
  r.td_time = t_fall;
  r.extras[kTdX] = x0[0];
  r.extras[kTdY] = y_td;
  r.extras[kTdYdot] = x0[3];
  if (traj) {
    traj->names = {"x_foot", "y", "xdot", "ydot"};
    traj->t.push_back(0.0);
    traj->x.push_back({x0[0] - xd * t_fall, y, xd, 0.0});
    traj->domain.push_back(0);
  }
  // The leg must compress at touch-down; a leg that would lengthen leaves the ground at once.
  if (x0[0] * x0[2] + x0[1] * x0[3] >= 0.0) {
    r.status = Status::Fail(Outcome::kNoApex, "leg lengthens at touch-down");
    return r;
  }
  hybrid::SimResult<4> sim;
  std::array<double, 12> st{};  // d x_take-off / d(y, xdot, theta_td), row-major 4 x 3
  if (traj) {
    sim = hybrid::Simulate(stance_, 0, 0.0, x0, opt_, TrajectoryRecorder{traj, t_fall});
  } else if (jac) {
    // Touch-down state's derivatives: x0 = (l0 cos th, l0 sin th, xdot, -g t_fall) with
    // t_fall = sqrt(2 (y - l0 sin th) / g), so d(-g t_fall)/dy = -1 / t_fall and
    // d(-g t_fall)/dth = l0 cos th / t_fall.
    const double c = std::cos(th), sn = std::sin(th);
    // clang-format off
    const std::array<double, 12> s0 = {0, 0, -p_.l0 * sn,
                                       0, 0, p_.l0 * c,
                                       0, 1, 0,
                                       -1.0 / t_fall, 0, p_.l0 * c / t_fall};
    // clang-format on
    const auto sens = hybrid::SimulateSensitivity<3>(stance_, 0, 0.0, x0, s0, opt_);
    sim = sens.sim;
    st = sens.S;  // includes the take-off time's dependence (the saltation correction)
  } else {
    sim = hybrid::Simulate(stance_, 0, 0.0, x0, opt_);
  }
  r.rhs_evals = sim.rhs_evals;
  if (sim.outcome != Outcome::kSectionReached) {
    r.status = Status::Fail(sim.outcome, "stance ended before take-off");
    return r;
  }
  const SlipStance::State& xt = sim.x;
  r.stance_time = sim.t;
  r.extras[kToX] = xt[0];
  r.extras[kToY] = xt[1];
  r.extras[kToXdot] = xt[2];
  r.extras[kToYdot] = xt[3];
  r.extras[kThetaTo] = std::atan2(xt[1], xt[0]);
  if (xt[3] <= 0.0) {
    r.status = Status::Fail(Outcome::kNoApex, "take-off moving down");
    return r;
  }
  // Ballistic rise from take-off to the next apex.
  const double t_rise = xt[3] / g;
  r.next = Vec(2);
  r.next[kY] = xt[1] + 0.5 * xt[3] * xt[3] / g;
  r.next[kXdot] = xt[2];
  r.step_time = t_fall + sim.t + t_rise;
  r.step_length = (xt[0] + xt[2] * t_rise) - (x0[0] - xd * t_fall);
  if (jac) {
    // Next apex (y_to + ydot_to^2 / (2 g), xdot_to): its rows in terms of the take-off state.
    for (int j = 0; j < 3; ++j) {
      jac[j] = st[1 * 3 + j] + xt[3] / g * st[3 * 3 + j];
      jac[3 + j] = st[2 * 3 + j];
    }
  }
  if (traj) {
    traj->t.push_back(r.step_time);
    traj->x.push_back({xt[0] + xt[2] * t_rise, r.next[kY], xt[2], 0.0});
    traj->domain.push_back(2);
  }
  r.status = Status::Ok();
  return r;
}

}  // namespace hopstab::models
