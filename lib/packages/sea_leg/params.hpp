// Parameters of the articulated series-elastic leg (Hutter, Remy & Siegwart, "Adaptive Control
// Strategies for Open-loop Dynamic Hopping"). The paper gives none of its physical values: the
// defaults are the proposed stand-ins of ../shared/PARAMETERS.md (configs/sea_leg.ini), plus
// the values this package had to choose itself (marked "chosen here").
//
// Conventions (eq. 2): gamma_H is the thigh angle from the downward vertical (forward > 0),
// gamma_K the knee flexion (0 = straight leg, > 0 flexed), so the shank's absolute angle is
// gamma_H - gamma_K and the foot sits at
//   x_fp = l_T sin(gamma_H) - l_S sin(gamma_K - gamma_H),
//   y_fp = y - l_T cos(gamma_H) - l_S cos(gamma_K - gamma_H),
// with y the hip (body) height. Spring deflections delta = gamma - phi (eq. 1), phi the motor
// angle on the joint side.
#pragma once

namespace hopstab::sea_leg {

struct SeaLegParams {
  // Segments (PARAMETERS.md).
  double l_t = 0.20, l_s = 0.20;            // thigh, shank length [m]
  double m_b = 3.0, m_t = 0.5, m_s = 0.25;  // body (with motors), thigh, shank mass [kg]
  double c_t = 0.06, i_t = 2.5e-3;          // thigh CoM from hip [m], inertia about CoM [kg m^2]
  double c_s = 0.08, i_s = 1.0e-3;          // shank CoM from knee [m], inertia [kg m^2]
  double g = 9.81;                          // [m/s^2]

  // Hip series-elastic actuator, eq. (1): tau = c delta + d delta'.
  double hip_c = 40.0;  // [N m/rad]
  double hip_d = 0.1;   // [N m s/rad]

  // Knee: one pre-compressed spring worked by two cables (Fig. 3), compressed whichever way
  // the joint turns. Ideal law tau = sign(delta) (P + c |delta|), set-valued at delta = 0
  // (the joint is locked to the motor while |tau| < P); regularised here by the cable
  // compliance as tau = c delta + P tanh(delta / knee_delta0): slope c + P / delta0 near
  // neutral ("stiff unloaded"), c once loaded. Damping blends from knee_d_unloaded near
  // neutral (the internal collisions of the unloaded pulley) to knee_d_loaded:
  // d(delta) = d_l + (d_u - d_l) sech^2(delta / delta0).
  double knee_c = 18.0;          // loaded stiffness (20 N/mm on a 30 mm pulley) [N m/rad]
  double knee_preload = 3.0;     // P [N m]
  double knee_delta0 = 0.01;     // width of the pre-loaded region (chosen here) [rad]
  double knee_d_loaded = 0.05;   // [N m s/rad]
  double knee_d_unloaded = 2.0;  // [N m s/rad]

  // Motors (joint side): a velocity servo with a first-order lag, rate- and torque-limited,
  // driving a rotor of reflected inertia rotor_j behind the spring:
  //   omega_ref = sat(omega_cmd + motor_kp (phi_cmd - phi), omega_max)
  //   tau_m     = sat(rotor_j (omega_ref - omega) / motor_lag - tau_spring, tau_max)
  //   rotor_j omega' = tau_m + tau_spring   (the spring pulls the rotor towards the joint)
  // Unsaturated this is exactly omega' = (omega_ref - omega) / motor_lag.
  double omega_max = 10.0;  // [rad/s]
  double tau_max = 15.0;    // [N m]
  double motor_lag = 0.02;  // [s]
  double motor_kp = 25.0;   // position gain of the servo, 1 / (2 motor_lag) (chosen here) [1/s]
  double rotor_j = 0.02;    // reflected rotor inertia (chosen here) [kg m^2]

  // Ground: rigid, plastic impact (eq. 11), Coulomb friction.
  double mu = 0.6;
  double ground_height = 0.0;  // true ground height [m] (the controller assumes 0)
  // Tangential foot speed below which a foot on the ground counts as at rest when the contact
  // mode is chosen after an impact or a slip stop (chosen here) [m/s].
  double slip_speed_tol = 1e-9;

  // Failure limits: the body (hip) closer to the ground than body_min, or the knee straighter
  // than knee_min (the leg's kinematic singularity), ends the simulation (chosen here).
  double body_min = 0.05;  // [m]
  double knee_min = 0.02;  // [rad]

  // Digital control (PARAMETERS.md).
  double sample_time = 0.002;  // [s]
  double delay = 0.015;        // sensing-to-actuation delay, rounded to the sample grid [s]

  // Energy bookkeeping states (motor work, damping and friction loss) are integrated when set.
  bool track_energy = true;

  int DelaySamples() const;  // round(delay / sample_time)
  // Check that the values make physical sense; throws std::invalid_argument naming the field.
  void Validate() const;
};

}  // namespace hopstab::sea_leg
