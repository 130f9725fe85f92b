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

void SeaLeg::Evaluate(const State& x, Terms* t) const {
  const double a = x[kGh], b = x[kGk], ad = x[kGhd], bd = x[kGkd];
  const double sa = std::sin(a), ca = std::cos(a);
  const double sab = std::sin(a - b), cab = std::cos(a - b);
  const double cb = ca * cab + sa * sab;  // cos(b) = cos(a - (a - b))
  const double w = ad - bd;               // shank angular velocity
  const double mt = p_.m_t, ms = p_.m_s, ct = p_.c_t, cs = p_.c_s, lt = p_.l_t, ls = p_.l_s;
  // M = m_b e_y e_y^T + sum_i (m_i J_i^T J_i + I_i r_i r_i^T) written out (J_t, J_s the
  // Jacobians of the thigh and shank centres; tests/sea_leg checks it against the segments'
  // kinetic energy).
  Mat3& M = t->M;
  M(0, 0) = p_.m_b + mt + ms;
  M(0, 1) = M(1, 0) = mt * ct * sa + ms * (lt * sa + cs * sab);
  M(0, 2) = M(2, 0) = -ms * cs * sab;
  M(1, 1) = mt * ct * ct + p_.i_t + p_.i_s + ms * (lt * lt + cs * cs + 2 * lt * cs * cb);
  M(1, 2) = M(2, 1) = -p_.i_s - ms * (lt * cs * cb + cs * cs);
  M(2, 2) = p_.i_s + ms * cs * cs;
  // f = sum_i J_i^T (m_i g_vec - m_i J_i' q'): gravity and centripetal terms per centre.
  const double fty = -mt * p_.g - mt * ct * ca * ad * ad;  // thigh, y (x part cancels)
  const double fsx = ms * (lt * sa * ad * ad + cs * sab * w * w);
  const double fsy = -ms * p_.g - ms * (lt * ca * ad * ad + cs * cab * w * w);
  t->f[0] = -p_.m_b * p_.g + fty + fsy;
  t->f[1] = -mt * p_.g * ct * sa + (lt * ca + cs * cab) * fsx + (lt * sa + cs * sab) * fsy;
  t->f[2] = -cs * cab * fsx - cs * sab * fsy;
  const double dh = a - x[kPhiH], dhd = ad - x[kOmH];
  const double dk = b - x[kPhiK], dkd = bd - x[kOmK];
  t->tau_h = HipTorque(dh, dhd);
  // Knee law of params.hpp with one exponential: tanh(z) and sech(z)^2 from e = exp(-2|z|).
  const double z = dk / p_.knee_delta0;
  const double e = std::exp(-2.0 * std::fabs(z));
  const double th = std::copysign((1.0 - e) / (1.0 + e), z);
  const double sech2 = 4.0 * e / ((1.0 + e) * (1.0 + e));
  t->d_k = p_.knee_d_loaded + (p_.knee_d_unloaded - p_.knee_d_loaded) * sech2;
  t->tau_k = p_.knee_c * dk + p_.knee_preload * th + t->d_k * dkd;
  t->f[1] -= t->tau_h;
  t->f[2] -= t->tau_k;
  ContactKinematics& k = t->ck;
  k.foot = Vec2(lt * sa + ls * sab, x[kY] - lt * ca - ls * cab);
  // Columns: w_N = d y_fp / dq, w_T = d x_fp / dq (eq. 2 is w_T^T q').
  k.W << 1, 0, lt * sa + ls * sab, lt * ca + ls * cab, -ls * sab, -ls * cab;
  k.foot_vel = Vec2(lt * ca * ad + ls * cab * w, x[kYd] + lt * sa * ad + ls * sab * w);
  k.bias = Vec2(lt * ca * ad * ad + ls * cab * w * w, -lt * sa * ad * ad - ls * sab * w * w);
}

double SeaLeg::FootSpeedX(const State& x) const {
  const double a = x[kGh], b = x[kGk];
  return p_.l_t * std::cos(a) * x[kGhd] + p_.l_s * std::cos(a - b) * (x[kGhd] - x[kGkd]);
}

Mat3 SeaLeg::Mass(const Vec3& q) const {
  State x{};
  x[kY] = q[0];
  x[kGh] = q[1];
  x[kGk] = q[2];
  Terms t;
  Evaluate(x, &t);
  return t.M;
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
  Terms t;
  Evaluate(x, &t);
  return t.f;
}

ContactKinematics SeaLeg::Contact(const Vec3& q, const Vec3& qd) const {
  State x{};
  for (int i = 0; i < 3; ++i) {
    x[kY + i] = q[i];
    x[kYd + i] = qd[i];
  }
  Terms t;
  Evaluate(x, &t);
  return t.ck;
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
