#include "packages/tslip/tslip.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "common/errors.hpp"
#include "hybrid/bracket_root.hpp"
#include "hybrid/sensitivity.hpp"

namespace hopstab::models {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
}  // namespace

const ParamSpecBinder<TslipParams>& TslipParams::Spec() {
  using P = TslipParams;
  static const ParamSpecBinder<P> b = [] {
    ParamSpecBinder<P> s;
    s.Real(&P::mass, "mass", "kg", "trunk mass m (Table I)").Above(0);
    s.Real(&P::inertia, "inertia", "kg m^2", "trunk moment of inertia J about the CoM (Table I)")
        .Above(0);
    s.Real(&P::r_com, "r_com", "m", "hip-CoM distance along the trunk axis").AtLeast(0);
    s.Real(&P::l0, "l0", "m", "leg rest length").Above(0);
    s.Real(&P::g, "g", "m/s^2", "gravitational acceleration").Above(0);
    s.Derived("k_tilde", "1", "dimensionless stiffness k l0 / (m g)").Above(0).OrElse("k");
    s.Real(&P::k, "k", "N/m", "leg stiffness").Above(0).OrElse("k_tilde");
    s.Real(&P::mu, "mu", "1", "VBLA weight of gravity vs velocity in the leg direction (eq. 1)")
        .AtLeast(0)
        .AtMost(1);
    s.Real(&P::r_vpp, "r_vpp", "m", "CoM-VPP distance").AtLeast(0);
    s.Real(&P::gamma, "gamma", "rad", "nominal VPP angle, clockwise from the trunk axis")
        .AtLeast(-kPi)
        .AtMost(kPi);
    s.Derived("l_min_frac", "1", "leg bottoms out below this fraction of l0")
        .Default(0.1)
        .AtLeast(0)
        .Below(1);
    s.Choice(&P::vbla_timing, "vbla_timing", {"continuous", "apex"},
             "when the VBLA direction is taken: continuously during the descent, or frozen at "
             "apex");
    s.Real(&P::flight_scan_step, "flight_scan_step", "s",
           "scan step of the touch-down sign search in flight")
        .Above(0);
    s.Real(&P::flight_root_tol, "flight_root_tol", "s", "bracket width of the touch-down time")
        .Above(0);
    s.Real(&P::flight_max_time, "flight_max_time", "s", "longest apex -> touch-down time searched")
        .Above(0);
    s.Real(&P::traj_flight_dt, "traj_flight_dt", "s",
           "sampling step of flight phases in recorded trajectories")
        .Above(0);
    s.Derive([](P& p, const ParamSet& v, const std::string&) {
      if (!v.IsExplicit("k")) p.k = v.Get("k_tilde") * p.mass * p.g / p.l0;
      p.l_min = v.Get("l_min_frac") * p.l0;
    });
    return s;
  }();
  return b;
}

TslipModel::TslipModel(const TslipParams& p, const hybrid::IntegratorOptions& opt)
    : p_(p), opt_(opt) {}

const ModelInfo& TslipModel::Describe() {
  static const ModelInfo i = {
      "tslip",
      "trunk-SLIP with VBLA and VPP posture control (Sharbafi et al., sec. II)",
      {{"y", "m", "CoM height at apex"},
       {"phi", "rad", "trunk angle from +x (pi/2 upright)"},
       {"xdot", "m/s", "CoM forward speed at apex"},
       {"phidot", "rad/s", "trunk angular velocity at apex"}},
      {{"gamma", "rad", "VPP angle for the next stance (clockwise from the trunk axis)"}},
      {
          {"td_leg_angle", "rad", "leg angle (foot to hip) from +x at touch-down"},
          {"to_leg_angle", "rad", "leg angle at take-off"},
          {"to_ydot", "m/s", "vertical CoM velocity at take-off"},
          {"max_torque", "N m", "largest |hip torque| over the stance steps"},
          {"min_leg", "m", "shortest leg over the stance steps"},
      },
      unsigned(StandardOutput::kStepTime) | unsigned(StandardOutput::kTdTime) |
          unsigned(StandardOutput::kStanceTime) | unsigned(StandardOutput::kStepLength),
      Capability::kVppPosture,
  };
  return i;
}

Vec TslipModel::UprightApex(double y) const {
  Vec s(4);
  s << y, kPi / 2.0, 0.0, 0.0;
  return s;
}

double TslipModel::FinalHeightEstimate(const Vec& s0) const {
  // Eq. 13: the forward and trunk kinetic energy at the first apex goes into height.
  return s0[kY] +
         (s0[kXdot] * s0[kXdot] + p_.inertia * s0[kPhidot] * s0[kPhidot] / p_.mass) / (2.0 * p_.g);
}
Vec TslipModel::NominalInput() const { return Vec::Constant(1, p_.gamma); }

void TslipModel::LegDirection(double vx, double vy, double* ox, double* oy) const {
  const double s = (1.0 - p_.mu) / std::sqrt(p_.g * p_.l0);  // eq. (1)
  const double a = s * vx, b = s * vy - p_.mu;
  const double n = std::hypot(a, b);
  *ox = a / n;
  *oy = b / n;
}

double TslipModel::Energy(const TslipStance::State& x) const {
  const double l = TslipStance(p_, 0.0).LegLength(x);
  const double v2 =
      x[TslipStance::kXd] * x[TslipStance::kXd] + x[TslipStance::kYd] * x[TslipStance::kYd];
  return 0.5 * p_.mass * v2 + 0.5 * p_.inertia * x[TslipStance::kPhid] * x[TslipStance::kPhid] +
         p_.mass * p_.g * x[TslipStance::kY] + 0.5 * p_.k * (p_.l0 - l) * (p_.l0 - l);
}

std::vector<Vec> TslipModel::NeutralLeftVectors(const Vec&, const Vec&) const {
  // The first row of the block structure of eq. (7): y_{k+1} = y_k to first order.
  Vec w = Vec::Zero(4);
  w[kY] = 1.0;
  return {w};
}

namespace {
// Stance observer: peak torque and shortest leg; optionally records the trajectory with the
// time and foot-position offsets of the stance within the map.
struct StanceObserver {
  const TslipStance* stance;
  Trajectory* traj;
  double t_offset, x_offset;
  double max_torque = 0.0, min_leg = kInf;
  void Step(int, double t, const TslipStance::State& x) {
    const TslipStance::Forces f = stance->Compute(x);
    max_torque = std::max(max_torque, std::fabs(f.tau));
    min_leg = std::min(min_leg, f.l);
    if (traj) {
      traj->t.push_back(t + t_offset);
      traj->x.push_back({x[0] + x_offset, x[1], x[2], x[3], x[4], x[5]});
      traj->domain.push_back(1);
    }
  }
  void Event(int, int, double, const TslipStance::State&) {}
};
}  // namespace

MapResult TslipModel::Map(const Vec& s, const Vec& u, Trajectory* traj) const {
  return MapImpl(s, u, traj, nullptr, nullptr);
}

MapResult TslipModel::MapWithJacobian(const Vec& s, const Vec& u, Mat* dFds, Mat* dFdu) const {
  return MapImpl(s, u, nullptr, dFds, dFdu);
}

namespace {
// The touch-down state's derivatives dx0/dq, q = (y0, phi0, xdot, phidot, gamma), row-major
// 6 x M (M = 4 without gamma, 5 with; the flight does not depend on gamma, so that column is
// 0). The touch-down time t solves h(t; q) = 0 with the foot height
//   h = y0 - g t^2 / 2 - r_com sin(phi0 + w t) + l0 O_y(xdot, v_y),
// v_y = -g t (continuous VBLA) or 0 (frozen at apex), so dt/dq = -(dh/dq) / (dh/dt) (implicit
// function theorem), and x0 = (r_com cos phi_td - l0 O_x, r_com sin phi_td - l0 O_y, phi_td,
// xdot, -g t, w) with phi_td = phi0 + w t. The unit leg direction O = (a, b) / |(a, b)|,
// a = c xdot, b = c v_y - mu, c = (1 - mu) / sqrt(g l0) (eq. 1) has dO/d(a, b) = (I - O O^T) / n.
template <int M>
std::array<double, 6 * M> TouchDownSeed(const TslipParams& p, double t, double phi_td, double w,
                                        double ox, double oy, double n, bool frozen) {
  const double g = p.g, rc = p.r_com, l0 = p.l0;
  const double c = (1.0 - p.mu) / std::sqrt(g * p.l0);
  const double doxdvx = c / n * (1.0 - ox * ox), doydvx = -c / n * ox * oy;
  const double doxdvy = -c / n * ox * oy, doydvy = c / n * (1.0 - oy * oy);
  const double dvydt = frozen ? 0.0 : -g;
  const double cphi = std::cos(phi_td), sphi = std::sin(phi_td);
  const double dhdt = -g * t - rc * cphi * w + l0 * doydvy * dvydt;
  // dh/dq (q = y0, phi0, xdot, w, gamma).
  const double dhdq[5] = {1.0, -rc * cphi, l0 * doydvx, -rc * cphi * t, 0.0};
  std::array<double, 6 * M> S{};
  for (int j = 0; j < M; ++j) {
    const double dt = -dhdq[j] / dhdt;
    const double evx = j == 2 ? 1.0 : 0.0, ew = j == 3 ? 1.0 : 0.0;
    const double dphi = (j == 1 ? 1.0 : 0.0) + ew * t + w * dt;
    const double dox = doxdvx * evx + doxdvy * dvydt * dt;
    const double doy = doydvx * evx + doydvy * dvydt * dt;
    S[0 * M + j] = -rc * sphi * dphi - l0 * dox;
    S[1 * M + j] = rc * cphi * dphi - l0 * doy;
    S[2 * M + j] = dphi;
    S[3 * M + j] = evx;
    S[4 * M + j] = -g * dt;
    S[5 * M + j] = ew;
  }
  return S;
}

// Next apex (y + ydot^2 / (2 g), phi + phidot ydot / g, xdot, phidot) from the take-off state
// xt and its sensitivities St (6 x M): the rows of dF/dq.
template <int M>
void ApexRows(const TslipStance::State& xt, const std::array<double, 6 * M>& St, double g,
              Mat* dFds, Mat* dFdu) {
  *dFds = Mat(4, 4);
  if (dFdu) *dFdu = Mat(4, M - 4);
  for (int j = 0; j < M; ++j) {
    const double col[4] = {St[1 * M + j] + xt[4] / g * St[4 * M + j],
                           St[2 * M + j] + xt[4] / g * St[5 * M + j] + xt[5] / g * St[4 * M + j],
                           St[3 * M + j], St[5 * M + j]};
    for (int i = 0; i < 4; ++i) {
      if (j < 4) {
        (*dFds)(i, j) = col[i];
      } else {
        (*dFdu)(i, j - 4) = col[i];
      }
    }
  }
}
}  // namespace

MapResult TslipModel::MapImpl(const Vec& s, const Vec& u, Trajectory* traj, Mat* dFds,
                              Mat* dFdu) const {
  MapResult r;
  r.extras.assign(kNumExtras, kNaN);
  const double y0 = s[kY], phi0 = s[kPhi], vx = s[kXdot], w = s[kPhidot], gamma = u[0];
  const double g = p_.g;
  if (!s.allFinite() || !std::isfinite(gamma)) {
    r.status = Status::Fail(Outcome::kNonFinite, "non-finite apex state or input");
    return r;
  }
  // Foot height during the descent from the apex (t = 0), with the VBLA leg direction.
  const bool frozen = p_.vbla_timing == 1;
  auto foot_height = [&](double t) {
    double ox, oy;
    LegDirection(vx, frozen ? 0.0 : -g * t, &ox, &oy);
    return y0 - 0.5 * g * t * t - p_.r_com * std::sin(phi0 + w * t) + p_.l0 * oy;
  };
  const double h0 = foot_height(0.0);
  if (!std::isfinite(h0)) {
    r.status = Status::Fail(Outcome::kNonFinite, "VBLA leg direction undefined");
    return r;
  }
  if (h0 <= 0.0) {
    r.status = Status::Fail(Outcome::kApexTooLow, "foot below the ground at apex");
    return r;
  }
  double ta = 0.0, tb = p_.flight_scan_step, ha = h0, hb = foot_height(tb);
  while (hb > 0.0) {
    if (tb > p_.flight_max_time) {
      r.status = Status::Fail(Outcome::kNoTouchdown, "no touch-down within flight_max_time");
      return r;
    }
    ta = tb;
    ha = hb;
    tb += p_.flight_scan_step;
    hb = foot_height(tb);
  }
  double t_td = tb;
  if (hb != 0.0) {
    const auto br =
        hybrid::BracketRoot(foot_height, ta, tb, ha, hb, p_.flight_root_tol, opt_.event_max_iter);
    t_td = 0.5 * (br.first + br.second);
  }
  // Touch-down state; the foot is placed at hip + l0 O so the leg starts at exactly l0.
  double ox, oy;
  LegDirection(vx, frozen ? 0.0 : -g * t_td, &ox, &oy);
  const double phi_td = phi0 + w * t_td;
  const double vy_td = -g * t_td;
  TslipStance::State x0 = {p_.r_com * std::cos(phi_td) - p_.l0 * ox,
                           p_.r_com * std::sin(phi_td) - p_.l0 * oy,
                           phi_td,
                           vx,
                           vy_td,
                           w};
  const double x_com_td = vx * t_td;       // CoM x from its apex position
  const double foot_x = x_com_td - x0[0];  // foot x in the same frame
  r.td_time = t_td;
  r.extras[kTdLegAngle] = std::atan2(-oy, -ox);
  if (traj) {
    traj->names = {"x", "y", "phi", "xdot", "ydot", "phidot"};
    for (double t = 0.0; t < t_td; t += p_.traj_flight_dt) {
      traj->t.push_back(t);
      traj->x.push_back({vx * t, y0 - 0.5 * g * t * t, phi0 + w * t, vx, -g * t, w});
      traj->domain.push_back(0);
    }
  }
  // The leg must compress at touch-down: hip velocity along e_l = -O must be negative.
  const double hvx = vx + p_.r_com * w * std::sin(phi_td);
  const double hvy = vy_td - p_.r_com * w * std::cos(phi_td);
  if (-(hvx * ox + hvy * oy) >= 0.0) {
    r.status = Status::Fail(Outcome::kNoTouchdown, "leg lengthens at touch-down");
    return r;
  }
  const TslipStance stance(p_, gamma);
  StanceObserver obs{&stance, traj, t_td, foot_x};
  hybrid::SimResult<6> sim;
  std::array<double, 24> st4{};
  std::array<double, 30> st5{};
  // |(a, b)| of LegDirection at touch-down (the normalisation of eq. 1's O).
  const double c_vbla = (1.0 - p_.mu) / std::sqrt(g * p_.l0);
  const double n = std::hypot(c_vbla * vx, c_vbla * (frozen ? 0.0 : vy_td) - p_.mu);
  if (dFds && dFdu) {
    const auto seed = TouchDownSeed<5>(p_, t_td, phi_td, w, ox, oy, n, frozen);
    const auto sens = hybrid::SimulateSensitivity<5, 1>(stance, 0, 0.0, x0, seed, opt_, obs);
    sim = sens.sim;
    st5 = sens.S;
  } else if (dFds) {
    const auto seed = TouchDownSeed<4>(p_, t_td, phi_td, w, ox, oy, n, frozen);
    const auto sens = hybrid::SimulateSensitivity<4>(stance, 0, 0.0, x0, seed, opt_, obs);
    sim = sens.sim;
    st4 = sens.S;
  } else {
    sim = hybrid::Simulate(stance, 0, 0.0, x0, opt_, obs);
  }
  r.rhs_evals = sim.rhs_evals;
  r.extras[kMaxTorque] = obs.max_torque;
  r.extras[kMinLeg] = obs.min_leg;
  if (sim.outcome != Outcome::kSectionReached) {
    r.status = Status::Fail(sim.outcome, "stance ended before take-off");
    return r;
  }
  const TslipStance::State& xt = sim.x;
  r.stance_time = sim.t;
  {
    const double hx = xt[0] - p_.r_com * std::cos(xt[2]);
    const double hy = xt[1] - p_.r_com * std::sin(xt[2]);
    r.extras[kToLegAngle] = std::atan2(hy, hx);
  }
  r.extras[kToYdot] = xt[4];
  if (xt[4] <= 0.0) {
    r.status = Status::Fail(Outcome::kNoApex, "take-off moving down");
    return r;
  }
  const double t_rise = xt[4] / g;
  const double t_to = t_td + sim.t;
  r.next = Vec(4);
  r.next[kY] = xt[1] + 0.5 * xt[4] * xt[4] / g;
  r.next[kPhi] = xt[2] + xt[5] * t_rise;
  r.next[kXdot] = xt[3];
  r.next[kPhidot] = xt[5];
  r.step_time = t_to + t_rise;
  const double x_apex = foot_x + xt[0] + xt[3] * t_rise;
  r.step_length = x_apex;
  if (dFds && dFdu) {
    ApexRows<5>(xt, st5, g, dFds, dFdu);
  } else if (dFds) {
    ApexRows<4>(xt, st4, g, dFds, nullptr);
  }
  if (traj) {
    for (double t = p_.traj_flight_dt; t < t_rise; t += p_.traj_flight_dt) {
      traj->t.push_back(t_to + t);
      traj->x.push_back({foot_x + xt[0] + xt[3] * t, xt[1] + xt[4] * t - 0.5 * g * t * t,
                         xt[2] + xt[5] * t, xt[3], xt[4] - g * t, xt[5]});
      traj->domain.push_back(2);
    }
    traj->t.push_back(t_to + t_rise);
    traj->x.push_back({x_apex, r.next[kY], r.next[kPhi], xt[3], 0.0, xt[5]});
    traj->domain.push_back(2);
  }
  r.status = Status::Ok();
  return r;
}

}  // namespace hopstab::models
