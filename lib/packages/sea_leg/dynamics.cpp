#include "packages/sea_leg/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hopstab::sea_leg {
namespace {
double Sat(double v, double lim) { return std::clamp(v, -lim, lim); }
// log(cosh(z)) without overflow.
double LogCosh(double z) {
  const double a = std::fabs(z);
  return a + std::log1p(std::exp(-2.0 * a)) - std::log(2.0);
}
}  // namespace

int SeaLegParams::DelaySamples() const {
  return static_cast<int>(std::lround(delay / sample_time));
}

void SeaLegParams::Validate() const {
  auto pos = [](double v, const char* name) {
    if (!(v > 0.0)) throw std::invalid_argument(std::string("sea_leg: ") + name + " must be > 0");
  };
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0)) throw std::invalid_argument(std::string("sea_leg: ") + name + " must be >= 0");
  };
  pos(l_t, "l_t");
  pos(l_s, "l_s");
  pos(m_b, "m_b");
  pos(m_t, "m_t");
  pos(m_s, "m_s");
  nonneg(i_t, "i_t");
  nonneg(i_s, "i_s");
  nonneg(g, "g");
  nonneg(hip_c, "hip_c");
  nonneg(hip_d, "hip_d");
  nonneg(knee_c, "knee_c");
  nonneg(knee_preload, "knee_preload");
  pos(knee_delta0, "knee_delta0");
  nonneg(knee_d_loaded, "knee_d_loaded");
  nonneg(knee_d_unloaded, "knee_d_unloaded");
  pos(omega_max, "omega_max");
  pos(tau_max, "tau_max");
  pos(motor_lag, "motor_lag");
  nonneg(motor_kp, "motor_kp");
  pos(rotor_j, "rotor_j");
  nonneg(mu, "mu");
  nonneg(slip_speed_tol, "slip_speed_tol");
  pos(sample_time, "sample_time");
  nonneg(delay, "delay");
}

SeaLeg::SeaLeg(const SeaLegParams& p) : p_(p) { p_.Validate(); }

Mat3 SeaLeg::Mass(const Vec3& q) const {
  const double sa = std::sin(q[1]), ca = std::cos(q[1]);
  const double sab = std::sin(q[1] - q[2]), cab = std::cos(q[1] - q[2]);
  Eigen::Matrix<double, 2, 3> jt, js;
  jt << 0, p_.c_t * ca, 0, 1, p_.c_t * sa, 0;
  js << 0, p_.l_t * ca + p_.c_s * cab, -p_.c_s * cab, 1, p_.l_t * sa + p_.c_s * sab, -p_.c_s * sab;
  Mat3 m = p_.m_t * jt.transpose() * jt + p_.m_s * js.transpose() * js;
  m(0, 0) += p_.m_b;
  m(1, 1) += p_.i_t + p_.i_s;  // thigh angle gamma_H; shank angle gamma_H - gamma_K
  m(2, 2) += p_.i_s;
  m(1, 2) -= p_.i_s;
  m(2, 1) -= p_.i_s;
  return m;
}

double SeaLeg::HipTorque(double delta, double delta_d) const {
  return p_.hip_c * delta + p_.hip_d * delta_d;
}
double SeaLeg::KneeDamping(double delta) const {
  const double s = 1.0 / std::cosh(delta / p_.knee_delta0);
  return p_.knee_d_loaded + (p_.knee_d_unloaded - p_.knee_d_loaded) * s * s;
}
double SeaLeg::KneeTorque(double delta, double delta_d) const {
  return p_.knee_c * delta + p_.knee_preload * std::tanh(delta / p_.knee_delta0) +
         KneeDamping(delta) * delta_d;
}
double SeaLeg::KneeElasticEnergy(double delta) const {
  return 0.5 * p_.knee_c * delta * delta +
         p_.knee_preload * p_.knee_delta0 * LogCosh(delta / p_.knee_delta0);
}

double SeaLeg::MotorAccel(double phi, double omega, double phi_cmd, double omega_cmd,
                          double tau_spring) const {
  const double omega_ref = Sat(omega_cmd + p_.motor_kp * (phi_cmd - phi), p_.omega_max);
  // The spring element pulls the rotor with +tau_spring (towards the joint angle); the servo
  // cancels it and accelerates the rotor as the lag asks, within the torque limit. Saturated,
  // the spring back-drives the rotor.
  const double tau_m =
      Sat(p_.rotor_j * (omega_ref - omega) / p_.motor_lag - tau_spring, p_.tau_max);
  return (tau_m + tau_spring) / p_.rotor_j;
}

Vec3 SeaLeg::FreeForce(const State& x) const {
  const double a = x[kGh], b = x[kGk], ad = x[kGhd], bd = x[kGkd];
  const double sa = std::sin(a), ca = std::cos(a);
  const double sab = std::sin(a - b), cab = std::cos(a - b);
  const double w = ad - bd;
  // Accelerations of the centres of mass at q'' = 0 (J_i' q').
  const Vec2 bt(-p_.c_t * sa * ad * ad, p_.c_t * ca * ad * ad);
  const Vec2 bs(-p_.l_t * sa * ad * ad - p_.c_s * sab * w * w,
                p_.l_t * ca * ad * ad + p_.c_s * cab * w * w);
  Eigen::Matrix<double, 2, 3> jt, js;
  jt << 0, p_.c_t * ca, 0, 1, p_.c_t * sa, 0;
  js << 0, p_.l_t * ca + p_.c_s * cab, -p_.c_s * cab, 1, p_.l_t * sa + p_.c_s * sab, -p_.c_s * sab;
  const Vec2 grav_t(0.0, -p_.m_t * p_.g), grav_s(0.0, -p_.m_s * p_.g);
  Vec3 f = jt.transpose() * (grav_t - p_.m_t * bt) + js.transpose() * (grav_s - p_.m_s * bs);
  f[0] -= p_.m_b * p_.g;
  f[1] -= HipTorque(a - x[kPhiH], ad - x[kOmH]);
  f[2] -= KneeTorque(b - x[kPhiK], bd - x[kOmK]);
  return f;
}

ContactKinematics SeaLeg::Contact(const Vec3& q, const Vec3& qd) const {
  const double a = q[1], b = q[2], ad = qd[1], bd = qd[2];
  const double sa = std::sin(a), ca = std::cos(a);
  const double sab = std::sin(a - b), cab = std::cos(a - b);
  const double w = ad - bd;
  ContactKinematics k;
  k.foot = Vec2(p_.l_t * sa + p_.l_s * sab, q[0] - p_.l_t * ca - p_.l_s * cab);
  // Columns: w_N = d y_fp / dq, w_T = d x_fp / dq (eq. 2 is w_T^T q').
  k.W << 1, 0, p_.l_t * sa + p_.l_s * sab, p_.l_t * ca + p_.l_s * cab, -p_.l_s * sab, -p_.l_s * cab;
  k.foot_vel = Vec2(k.W.col(1).dot(qd), k.W.col(0).dot(qd));
  k.bias = Vec2(p_.l_t * ca * ad * ad + p_.l_s * cab * w * w,
                -p_.l_t * sa * ad * ad - p_.l_s * sab * w * w);
  return k;
}

double SeaLeg::Kinetic(const State& x) const {
  const Vec3 qd = Qd(x);
  return 0.5 * qd.dot(Mass(Q(x)) * qd);
}

double SeaLeg::Energy(const State& x) const {
  const double a = x[kGh], b = x[kGk];
  const double y_t = x[kY] - p_.c_t * std::cos(a);
  const double y_s = x[kY] - p_.l_t * std::cos(a) - p_.c_s * std::cos(a - b);
  const double dh = a - x[kPhiH];
  return Kinetic(x) + p_.g * (p_.m_b * x[kY] + p_.m_t * y_t + p_.m_s * y_s) +
         0.5 * p_.hip_c * dh * dh + KneeElasticEnergy(b - x[kPhiK]);
}

Vec2 SeaLeg::Foot(double y, double gh, double gk) const {
  return {p_.l_t * std::sin(gh) + p_.l_s * std::sin(gh - gk),
          y - p_.l_t * std::cos(gh) - p_.l_s * std::cos(gh - gk)};
}
double SeaLeg::FootBelowHip(double gh, double gk) const {
  return p_.l_t * std::cos(gh) + p_.l_s * std::cos(gh - gk);
}

}  // namespace hopstab::sea_leg
