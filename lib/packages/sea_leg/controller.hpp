// The three-phase open-loop hopping controller of sec. II (Fig. 4) with the adaptive
// spring-compression estimates, and its 2-phase variant (no pre-impact speed matching).
//
// Phases and transitions (motor encoders and spring deflections only, never the true contact
// state; the body's vertical state is read once per jump, at the stance -> flight transition,
// for the flight-time estimate of eq. 10):
//  [A] stance: knee motor thrust at -omega_knee (extension); hip motor on the profile of
//      eqs. (5)-(6) from the estimates delta_hat(t) (PARAMETERS.md readings: eq. 5's
//      denominator l_T cos gH + l_S cos(gK - gH); predicted joint angle gamma_hat = phi +
//      delta_hat; hip command phi_H = gamma_hat_H - delta_hat_H). -> [B] by eq. (7):
//      phi_H < phi_h_takeoff or phi_K < phi_k_takeoff.
//  [B] flight: motors to the landing pose (eq. 9), timer from the transition; the expected
//      flight time t_flight comes from a ballistic body model with the state at the transition
//      landing at the nominal ground (height 0). -> [C] at t > t_flight - epsilon (eq. 10),
//      3-phase only.
//  [C] speed matching: joint speeds that cancel the tangential impulse of eq. (11) for the
//      estimated y'- and minimise the foot speed, integrated from the landing pose (the paper's
//      ODE), played as motor position and velocity set-points.
//  [B]/[C] -> [A] by eq. (12): |delta_K| > delta_k_unloaded and (both, the text's reading) or
//      (or, the equation's) |delta_H| > delta_h_unloaded; armed only once the knee has been
//      unloaded after the take-off transition.
//
// Time indexing: command i of a stance (i = 0 at the detection sample) reaches the motor at
// sample i + D (D = DelaySamples()). The estimate delta_hat(i) is the deflection expected when
// command i acts, so the measurement delta'(i) after a jump is the deflection sensed at stance
// sample i + D; the update of eq. (4) works on these time-indexed profiles:
//   delta_hat^{k+1}(i) = (1 - k) delta_hat^k(i) + k delta'(i).
// Samples past the measured stance hold the last measured value.
#pragma once

#include <memory>
#include <vector>

#include "packages/sea_leg/dynamics.hpp"
#include "packages/sea_leg/system.hpp"

namespace hopstab::sea_leg {

struct ControllerParams {
  double omega_knee = 5.0;          // knee thrust speed omega_Knee^desired [rad/s]
  double gamma_h_flight = 0.6;      // landing pose (eq. 8) [rad]
  double gamma_k_flight = 1.2;      // [rad]
  double phi_h_takeoff = -10.0;     // eq. (7) thresholds [rad] (hip: off by default)
  double phi_k_takeoff = 0.5;       // [rad]
  double delta_h_unloaded = 0.005;  // eq. (12) thresholds [rad]
  double delta_k_unloaded = 0.03;   // [rad]
  bool detect_both = true;          // eq. (12) "both" (the text) vs "or" (the equation)
  bool speed_matching = true;       // 3-phase (true) or 2-phase (false)
  double epsilon = 0.06;            // speed-matching phase length before the expected impact [s]
  double update_k = 0.6;            // k of eq. (4)
  int profile_samples = 250;        // length of the time-indexed estimate profiles
  void Validate() const;            // throws std::invalid_argument naming the field
};

// delta_hat_H(i), delta_hat_K(i) on the stance sample grid.
struct Estimates {
  std::vector<double> hip, knee;
  static Estimates Zero(int n) {
    return {std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  }
};

// Eq. (5): d gamma_H / dt for the foot to move vertically (eq. 2 = 0) given gamma_K'.
double HipRateForVerticalFoot(const SeaLegParams& p, double gh, double gk, double gk_dot);

// Joint speeds [gH', gK'] at pose (gh, gk) and body speed yd that make the tangential impulse
// of eq. (11) zero (sec. II, pre-impact speed matching); of the one-parameter family, the
// smallest joint speeds (the paper's "minimise |v_fp|" is degenerate: see the .cpp).
Vec2 SpeedMatchingRates(const SeaLeg& leg, double gh, double gk, double yd);

// Hip motor plan of eqs. (5)-(6) for one stance: knee motor phi_K(i) = phi_k0 - omega_knee i Ts,
// gamma_hat_K = phi_K + delta_hat_K, gamma_hat_H from eq. (5) by RK4 (gamma_hat_K linear
// between samples) from phi_h0 + delta_hat_H(0); phi_H(i) = gamma_hat_H(i) - delta_hat_H(i).
struct StancePlan {
  std::vector<double> phi_h, omega_h, phi_k, omega_k;
};
StancePlan PlanStance(const SeaLeg& leg, const ControllerParams& c, const Estimates& est,
                      double phi_h0, double phi_k0);

class HoppingController : public SampledController {
 public:
  enum Phase { kStance = 0, kFlight = 1, kSpeed = 2 };
  HoppingController(const SeaLeg& leg, const ControllerParams& c, Estimates est);

  // Start a jump at apex (controller in flight, timer running from here).
  void BeginJump();
  MotorCommand Sample(const Sensors& s) override;
  // The landing-pose command (what the servos hold at apex).
  MotorCommand FlightCommand() const;

  // After a jump: the measurement delta'(i) and eq. (4)'s update. Returns the largest change
  // |delta_hat^{k+1} - delta_hat^k| over the profile [rad]; 0 when no stance was measured.
  double Adapt();
  const Estimates& estimates() const { return est_; }
  // The measurement of the last jump (empty if no stance).
  Estimates Measurement() const;

  Phase phase() const { return phase_; }
  int stances() const { return stances_; }
  double takeoff_time() const { return t_takeoff_; }     // eq. (7) transition [s]
  double expected_flight() const { return t_flight_; }   // eq. (10)'s t_flight [s]
  double speed_phase_start() const { return t_speed_; }  // [s], NaN if none

 private:
  void EnterFlight(const Sensors& s);
  void PlanSpeedPhase(double yd_minus);

  const SeaLeg& leg_;
  ControllerParams c_;
  Estimates est_;
  int delay_;
  // Per-jump state.
  Phase phase_ = kFlight;
  bool armed_ = false;  // eq. (12) armed once the knee was unloaded since take-off
  int stances_ = 0;
  int i_ = 0;  // samples since the phase started
  StancePlan plan_;
  std::vector<double> sensed_h_, sensed_k_;  // deflections at stance samples
  size_t stance_cmds_ = 0;                   // stance commands issued (until eq. 7)
  MotorCommand last_;
  double t_takeoff_ = 0.0, t_flight_ = 0.0, t_speed_ = 0.0;
  std::vector<double> speed_h_, speed_k_, speed_wh_, speed_wk_;
};

}  // namespace hopstab::sea_leg
