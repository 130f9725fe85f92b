// Multibody dynamics of the articulated series-elastic leg, q = [y, gamma_H, gamma_K]
// (conventions in params.hpp).
//
// Equations of motion in the projected Newton-Euler form the paper uses (ref. [25]):
//   M(q) q'' = f(q, q', phi, omega) + W(q) lambda,
//   M = m_b e_y e_y^T + sum_i (m_i J_i^T J_i + I_i r_i r_i^T),
//   f = -sum_i m_i J_i^T (J_i' q') + Q_gravity + Q_springs,
// with J_i the Jacobians of the thigh and shank centres of mass, r_i the (constant) Jacobians of
// their absolute angles (thigh: gamma_H, shank: gamma_H - gamma_K), Q_springs = [0, -tau_H,
// -tau_K] (eq. 1), and W = [w_N, w_T] the transposed Jacobians of the foot's vertical and
// horizontal position: the generalised directions of the normal and tangential contact force
// lambda = [lambda_N, lambda_T] (eq. 11's W).
//
// The motors are the rate- and torque-limited servo of params.hpp; their rotors sit behind the
// springs, so an impact changes q' only, never omega.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>

#include "packages/sea_leg/params.hpp"

namespace hopstab::sea_leg {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat32 = Eigen::Matrix<double, 3, 2>;

// Engine state: generalised coordinates and velocities, motor angles and velocities, and the
// energy bookkeeping integrals (frozen at 0 unless SeaLegParams::track_energy).
enum Index {
  kY = 0,
  kGh,      // gamma_H [rad]
  kGk,      // gamma_K [rad]
  kYd,      // [m/s]
  kGhd,     // [rad/s]
  kGkd,     // [rad/s]
  kPhiH,    // hip motor angle [rad]
  kOmH,     // hip motor velocity [rad/s]
  kPhiK,    // knee motor angle [rad]
  kOmK,     // knee motor velocity [rad/s]
  kWMotor,  // work done by the motors on the leg, int -(tau_H omega_H + tau_K omega_K) dt [J]
  kEDamp,   // energy lost in the spring dampers, int sum d delta'^2 dt [J]
  kEFric,   // energy lost to sliding friction, int mu N |x_fp'| dt [J]
  kDim
};
using State = std::array<double, kDim>;

// Motor set-points held by the digital controller between samples (zero-order hold).
struct MotorCommand {
  std::array<double, 2> phi{};    // [hip, knee] position set-point [rad]
  std::array<double, 2> omega{};  // velocity feed-forward [rad/s]
};

// Everything the contact laws need at one (q, q').
struct ContactKinematics {
  Vec2 foot;      // [x_fp, y_fp] [m]
  Vec2 foot_vel;  // [x_fp', y_fp'] [m/s]
  Mat32 W;        // [w_N, w_T] (columns: d y_fp / dq, d x_fp / dq)
  Vec2 bias;      // [w_N'^T q', w_T'^T q']: foot acceleration at q'' = 0 [m/s^2]
};

// Everything the flow needs at one state, computed with one set of sines and cosines.
struct Terms {
  Mat3 M;
  Vec3 f;  // FreeForce
  ContactKinematics ck;
  double tau_h = 0, tau_k = 0;  // spring torques (eq. 1) [N m]
  double d_k = 0;               // knee damping coefficient at this deflection [N m s/rad]
};

class SeaLeg {
 public:
  explicit SeaLeg(const SeaLegParams& p);
  const SeaLegParams& params() const { return p_; }

  void Evaluate(const State& x, Terms* t) const;
  Mat3 Mass(const Vec3& q) const;
  // f(q, q', motors) of the header (Coriolis/centripetal, gravity and springs).
  Vec3 FreeForce(const State& x) const;
  ContactKinematics Contact(const Vec3& q, const Vec3& qd) const;

  // Spring torques tau = c delta + d delta' on the joints (eq. 1; knee law in params.hpp).
  double HipTorque(double delta, double delta_d) const;
  double KneeTorque(double delta, double delta_d) const;
  double KneeDamping(double delta) const;
  double KneeElasticEnergy(double delta) const;

  // Motor acceleration of the servo (params.hpp) given the spring torque on the rotor.
  double MotorAccel(double phi, double omega, double phi_cmd, double omega_cmd,
                    double tau_spring) const;

  // Mechanical energy of the leg: kinetic + gravitational (zero at y = 0) + spring [J].
  double Energy(const State& x) const;
  // Kinetic energy of the leg segments and body [J].
  double Kinetic(const State& x) const;

  static Vec3 Q(const State& x) { return {x[kY], x[kGh], x[kGk]}; }
  static Vec3 Qd(const State& x) { return {x[kYd], x[kGhd], x[kGkd]}; }
  // Foot position [x, y] and the leg length (hip to foot) of a pose.
  Vec2 Foot(double y, double gh, double gk) const;
  double FootBelowHip(double gh, double gk) const;  // y - y_fp [m]
  double FootSpeedX(const State& x) const;          // x_fp' (eq. 2) [m/s]

 private:
  SeaLegParams p_;
};

}  // namespace hopstab::sea_leg
