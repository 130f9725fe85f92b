#include "packages/sea_leg/controller.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hopstab::sea_leg {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

void ControllerParams::Validate() const {
  auto fail = [](const char* f, const char* rule) {
    throw std::invalid_argument(std::string("sea_leg controller: ") + f + " " + rule);
  };
  if (!(omega_knee > 0)) fail("omega_knee", "must be > 0");
  if (!(gamma_k_flight > 0)) fail("gamma_k_flight", "must be > 0 (a flexed knee)");
  if (!(delta_h_unloaded >= 0)) fail("delta_h_unloaded", "must be >= 0");
  if (!(delta_k_unloaded > 0)) fail("delta_k_unloaded", "must be > 0");
  if (!(epsilon >= 0)) fail("epsilon", "must be >= 0");
  if (!(update_k >= 0 && update_k <= 1)) fail("update_k", "must be in [0, 1]");
  if (profile_samples < 2) fail("profile_samples", "must be >= 2");
}

double HipRateForVerticalFoot(const SeaLegParams& p, double gh, double gk, double gk_dot) {
  // eq. (5) with the corrected denominator (PARAMETERS.md).
  const double c = p.l_s * std::cos(gk - gh);
  return c * gk_dot / (p.l_t * std::cos(gh) + c);
}

Vec2 SpeedMatchingRates(const SeaLeg& leg, double gh, double gk, double yd) {
  const Vec3 q(0.0, gh, gk);  // M and W do not depend on y
  const Mat3 Minv = leg.Mass(q).inverse();
  const ContactKinematics ck = leg.Contact(q, Vec3::Zero());
  const Eigen::Matrix2d A = ck.W.transpose() * Minv * ck.W;
  // Lambda_T = r^T q'- (eq. 11's second row), linear in u = [gH', gK'] for the given y'.
  const Eigen::RowVector3d r = -(A.inverse() * ck.W.transpose()).row(1);
  // Lambda_T = 0 fixes only the direction of the foot velocity (v_fp parallel to
  // (W^T M^-1 W) e_N), not its size, so "minimise |v_fp|" alone has the degenerate answer
  // v_fp = 0 (the foot held at rest: no impact at all). Reading used here: the smallest joint
  // speeds |u| with Lambda_T = 0, i.e. u = -r_0 y' rho / |rho|^2 with rho = (r_1, r_2).
  const Vec2 rho(r[1], r[2]);
  return -r[0] * yd * rho / rho.squaredNorm();
}

StancePlan PlanStance(const SeaLeg& leg, const ControllerParams& c, const Estimates& est,
                      double phi_h0, double phi_k0) {
  const SeaLegParams& p = leg.params();
  const int n = c.profile_samples;
  const double ts = p.sample_time;
  StancePlan plan;
  plan.phi_k.resize(n);
  plan.omega_k.assign(n, -c.omega_knee);
  plan.phi_h.resize(n);
  plan.omega_h.resize(n);
  std::vector<double> gk(n);
  for (int i = 0; i < n; ++i) {
    plan.phi_k[i] = phi_k0 - c.omega_knee * ts * i;
    gk[i] = plan.phi_k[i] + est.knee[i];  // gamma_hat_K = phi_K + delta_hat_K
  }
  double gh = phi_h0 + est.hip[0];
  plan.phi_h[0] = phi_h0;
  for (int i = 0; i + 1 < n; ++i) {
    const double gkd = (gk[i + 1] - gk[i]) / ts;
    auto f = [&](double tau, double h) {
      return HipRateForVerticalFoot(p, h, gk[i] + gkd * tau, gkd);
    };
    // One RK4 step per sample interval (gamma_hat_K is linear on it).
    const double k1 = f(0, gh), k2 = f(0.5 * ts, gh + 0.5 * ts * k1);
    const double k3 = f(0.5 * ts, gh + 0.5 * ts * k2), k4 = f(ts, gh + ts * k3);
    gh += ts / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    plan.phi_h[i + 1] = gh - est.hip[i + 1];  // eq. (6)
  }
  for (int i = 0; i + 1 < n; ++i) plan.omega_h[i] = (plan.phi_h[i + 1] - plan.phi_h[i]) / ts;
  plan.omega_h[n - 1] = plan.omega_h[n - 2];
  return plan;
}

HoppingController::HoppingController(const SeaLeg& leg, const ControllerParams& c, Estimates est)
    : leg_(leg), c_(c), est_(std::move(est)), delay_(leg.params().DelaySamples()) {
  c_.Validate();
  if (static_cast<int>(est_.hip.size()) != c_.profile_samples ||
      static_cast<int>(est_.knee.size()) != c_.profile_samples)
    throw std::invalid_argument("sea_leg controller: estimate profiles must have profile_samples");
  last_ = FlightCommand();
}

MotorCommand HoppingController::FlightCommand() const {
  MotorCommand m;
  m.phi = {c_.gamma_h_flight, c_.gamma_k_flight};  // eq. (9)
  return m;
}

void HoppingController::BeginJump() {
  phase_ = kFlight;
  armed_ = false;
  stances_ = 0;
  i_ = -1;  // the first sample starts the flight timer from the apex state
  sensed_h_.clear();
  sensed_k_.clear();
  stance_cmds_ = 0;
  t_speed_ = kNaN;
}

void HoppingController::EnterFlight(const Sensors& s) {
  phase_ = kFlight;
  i_ = 0;
  armed_ = false;
  t_takeoff_ = s.t;
  // Eq. (10)'s expected flight time: ballistic body from the sensed state, landing when the
  // hip is the landing pose's leg length above the nominal ground.
  const double y_land = leg_.FootBelowHip(c_.gamma_h_flight, c_.gamma_k_flight);
  const double g = leg_.params().g;
  const double disc = s.yd * s.yd + 2.0 * g * (s.y - y_land);
  t_flight_ = disc > 0 ? (s.yd + std::sqrt(disc)) / g : 0.0;
  if (c_.speed_matching) PlanSpeedPhase(s.yd - g * t_flight_);
}

void HoppingController::PlanSpeedPhase(double yd_minus) {
  const SeaLegParams& p = leg_.params();
  const double ts = p.sample_time;
  const int n = static_cast<int>(std::ceil(2.0 * c_.epsilon / ts)) + 2;
  speed_h_.resize(n);
  speed_k_.resize(n);
  speed_wh_.resize(n);
  speed_wk_.resize(n);
  // The paper's ODE: gamma' = the impulse-cancelling rates, from the landing pose.
  Vec2 g(c_.gamma_h_flight, c_.gamma_k_flight);
  auto rates = [&](const Vec2& x) {
    Vec2 r = SpeedMatchingRates(leg_, x[0], x[1], yd_minus);
    return Vec2(std::clamp(r[0], -p.omega_max, p.omega_max),
                std::clamp(r[1], -p.omega_max, p.omega_max));
  };
  for (int j = 0; j < n; ++j) {
    const Vec2 k1 = rates(g);
    speed_h_[j] = g[0];
    speed_k_[j] = g[1];
    speed_wh_[j] = k1[0];
    speed_wk_[j] = k1[1];
    const Vec2 k2 = rates(g + 0.5 * ts * k1), k3 = rates(g + 0.5 * ts * k2);
    const Vec2 k4 = rates(g + ts * k3);
    g += ts / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
}

MotorCommand HoppingController::Sample(const Sensors& s) {
  const int n = c_.profile_samples;
  if (i_ < 0) EnterFlight(s);
  if (phase_ == kStance) {
    sensed_h_.push_back(s.delta[0]);
    sensed_k_.push_back(s.delta[1]);
    // eq. (7), or the end of the profile.
    if (s.phi[0] < c_.phi_h_takeoff || s.phi[1] < c_.phi_k_takeoff || i_ >= n) {
      stance_cmds_ = static_cast<size_t>(i_);
      EnterFlight(s);
      return last_ = FlightCommand();
    }
    MotorCommand m;
    m.phi = {plan_.phi_h[i_], plan_.phi_k[i_]};
    m.omega = {plan_.omega_h[i_], plan_.omega_k[i_]};
    ++i_;
    return last_ = m;
  }
  // Flight or speed matching. Keep sensing D samples past the stance so that every stance
  // command has its measurement (delta' at i + D).
  if (stances_ > 0 && sensed_h_.size() < stance_cmds_ + static_cast<size_t>(delay_)) {
    sensed_h_.push_back(s.delta[0]);
    sensed_k_.push_back(s.delta[1]);
  }
  if (!armed_ && std::fabs(s.delta[1]) < c_.delta_k_unloaded) armed_ = true;
  const bool knee = std::fabs(s.delta[1]) > c_.delta_k_unloaded;
  const bool hip = std::fabs(s.delta[0]) > c_.delta_h_unloaded;
  if (armed_ && stances_ == 0 && (c_.detect_both ? (knee && hip) : (knee || hip))) {
    // eq. (12): touch-down detected, stance from here.
    phase_ = kStance;
    ++stances_;
    plan_ = PlanStance(leg_, c_, est_, last_.phi[0], last_.phi[1]);
    sensed_h_.assign(1, s.delta[0]);
    sensed_k_.assign(1, s.delta[1]);
    MotorCommand m;
    m.phi = {plan_.phi_h[0], plan_.phi_k[0]};
    m.omega = {plan_.omega_h[0], plan_.omega_k[0]};
    i_ = 1;
    return last_ = m;
  }
  if (phase_ == kFlight && c_.speed_matching && stances_ == 0 &&
      s.t - t_takeoff_ > t_flight_ - c_.epsilon) {
    phase_ = kSpeed;  // eq. (10)
    t_speed_ = s.t;
    i_ = 0;
  }
  if (phase_ == kSpeed) {
    const int j = std::min(i_, static_cast<int>(speed_h_.size()) - 1);
    MotorCommand m;
    m.phi = {speed_h_[j], speed_k_[j]};
    m.omega = {speed_wh_[j], speed_wk_[j]};
    ++i_;
    return last_ = m;
  }
  return last_ = FlightCommand();
}

Estimates HoppingController::Measurement() const {
  Estimates m;
  if (sensed_h_.empty()) return m;
  const int n = c_.profile_samples;
  m.hip.resize(n);
  m.knee.resize(n);
  const int avail = static_cast<int>(sensed_h_.size());
  for (int i = 0; i < n; ++i) {
    const int j = std::min(i + delay_, avail - 1);  // hold the last measured value
    m.hip[i] = sensed_h_[j];
    m.knee[i] = sensed_k_[j];
  }
  return m;
}

double HoppingController::Adapt() {
  const Estimates m = Measurement();
  if (m.hip.empty()) return 0.0;
  double change = 0.0;
  for (int i = 0; i < c_.profile_samples; ++i) {
    const double h = (1 - c_.update_k) * est_.hip[i] + c_.update_k * m.hip[i];  // eq. (4)
    const double k = (1 - c_.update_k) * est_.knee[i] + c_.update_k * m.knee[i];
    change = std::max({change, std::fabs(h - est_.hip[i]), std::fabs(k - est_.knee[i])});
    est_.hip[i] = h;
    est_.knee[i] = k;
  }
  return change;
}

}  // namespace hopstab::sea_leg
