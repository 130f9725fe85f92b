#include "packages/sea_leg/model.hpp"

#include <cmath>
#include <stdexcept>

#include "common/errors.hpp"

namespace hopstab::sea_leg {

const models::ParamSpecBinder<SeaLegModelParams>& SeaLegModelParams::Spec() {
  using P = SeaLegModelParams;
  static const models::ParamSpecBinder<P> b = [] {
    models::ParamSpecBinder<P> s;
    s.Real(&P::l_t, "l_t", "m", "thigh length").Above(0);
    s.Real(&P::l_s, "l_s", "m", "shank length").Above(0);
    s.Real(&P::m_b, "m_b", "kg", "body mass (motors and differential ride on it)").Above(0);
    s.Real(&P::m_t, "m_t", "kg", "thigh mass").Above(0);
    s.Real(&P::m_s, "m_s", "kg", "shank mass").Above(0);
    s.Real(&P::c_t, "c_t", "m", "thigh centre of mass from the hip").AtLeast(0);
    s.Real(&P::i_t, "i_t", "kg m^2", "thigh inertia about its centre").AtLeast(0);
    s.Real(&P::c_s, "c_s", "m", "shank centre of mass from the knee").AtLeast(0);
    s.Real(&P::i_s, "i_s", "kg m^2", "shank inertia about its centre").AtLeast(0);
    s.Real(&P::g, "g", "m/s^2", "gravitational acceleration").Above(0);
    s.Real(&P::hip_c, "hip_c", "N m/rad", "hip series spring (eq. 1)").Above(0);
    s.Real(&P::hip_d, "hip_d", "N m s/rad", "hip spring damping (eq. 1)").AtLeast(0);
    s.Real(&P::knee_c, "knee_c", "N m/rad", "knee spring, loaded (Fig. 3)").Above(0);
    s.Real(&P::knee_preload, "knee_preload", "N m", "knee spring pre-load P").AtLeast(0);
    s.Real(&P::knee_delta0, "knee_delta0", "rad",
           "width of the pre-loaded knee region (cable compliance; tau = c d + P tanh(d/d0))")
        .Above(0);
    s.Real(&P::knee_d_loaded, "knee_d_loaded", "N m s/rad", "knee damping, loaded").AtLeast(0);
    s.Real(&P::knee_d_unloaded, "knee_d_unloaded", "N m s/rad",
           "knee damping near neutral (unloaded pulley)")
        .AtLeast(0);
    s.Real(&P::omega_max, "omega_max", "rad/s", "motor speed limit (joint side)").Above(0);
    s.Real(&P::tau_max, "tau_max", "N m", "motor torque limit (joint side)").Above(0);
    s.Real(&P::motor_lag, "motor_lag", "s", "servo first-order lag").Above(0);
    s.Real(&P::motor_kp, "motor_kp", "1/s", "servo position gain").AtLeast(0);
    s.Real(&P::rotor_j, "rotor_j", "kg m^2", "reflected rotor inertia (joint side)").Above(0);
    s.Real(&P::mu, "mu", "1", "Coulomb friction coefficient").AtLeast(0);
    s.Real(&P::ground_height, "ground_height", "m",
           "true ground height (the controller assumes 0)");
    s.Real(&P::slip_speed_tol, "slip_speed_tol", "m/s",
           "foot speed below which a foot on the ground is at rest when the contact mode is chosen")
        .AtLeast(0);
    s.Real(&P::body_min, "body_min", "m", "failure: hip this close to the ground").Above(0);
    s.Real(&P::knee_min, "knee_min", "rad", "failure: knee straighter than this").Above(0);
    s.Real(&P::sample_time, "sample_time", "s", "controller sample time").Above(0);
    s.Real(&P::delay, "delay", "s", "sensing-to-actuation delay (rounded to the sample grid)")
        .AtLeast(0);
    s.Flag(&P::track_energy, "track_energy",
           "1: integrate motor work, damping and friction loss (extras)");
    s.Real(&P::omega_knee, "omega_knee", "rad/s", "knee thrust speed in stance").Above(0);
    s.Real(&P::gamma_h_flight, "gamma_h_flight", "rad", "landing pose, hip (eq. 8)");
    s.Real(&P::gamma_k_flight, "gamma_k_flight", "rad", "landing pose, knee (eq. 8)").Above(0);
    s.Real(&P::phi_h_takeoff, "phi_h_takeoff", "rad", "eq. 7 hip motor threshold");
    s.Real(&P::phi_k_takeoff, "phi_k_takeoff", "rad", "eq. 7 knee motor threshold");
    s.Real(&P::delta_h_unloaded, "delta_h_unloaded", "rad", "eq. 12 hip spring threshold")
        .AtLeast(0);
    s.Real(&P::delta_k_unloaded, "delta_k_unloaded", "rad", "eq. 12 knee spring threshold")
        .Above(0);
    s.Choice(&P::detect_both, "touchdown_rule", {"either", "both"},
             "eq. 12: both springs past their thresholds (the text) or either (the equation)");
    s.Choice(&P::speed_matching, "phases", {"two", "three"},
             "three: with pre-impact speed matching; two: without");
    s.Real(&P::epsilon, "epsilon", "s", "speed-matching phase before the expected impact (eq. 10)")
        .AtLeast(0);
    s.Real(&P::update_k, "update_k", "1", "adaptation factor k of eq. 4").AtLeast(0).AtMost(1);
    s.Count(&P::profile_samples, "profile_samples", "length of the estimate profiles (samples)")
        .AtLeast(2);
    s.Count(&P::adapt_jumps, "adapt_jumps",
            "adaptation iterations from zero estimates when the model is built")
        .AtLeast(0);
    s.Real(&P::start_clearance, "start_clearance", "m",
           "foot clearance of the standard starting apex")
        .Above(0);
    return s;
  }();
  return b;
}

State StartApex(const SeaLeg& leg, const ControllerParams& c, double clearance) {
  State x{};
  x[kGh] = x[kPhiH] = c.gamma_h_flight;
  x[kGk] = x[kPhiK] = c.gamma_k_flight;
  x[kY] =
      leg.params().ground_height + leg.FootBelowHip(c.gamma_h_flight, c.gamma_k_flight) + clearance;
  return x;
}

SeaLegModel::SeaLegModel(const SeaLegModelParams& p, const hybrid::IntegratorOptions& opt)
    : p_(p), opt_(opt), leg_(p.leg()) {
  p_.controller().Validate();
  // The converged open-loop hop: adapt from zero estimates (sec. II) for adapt_jumps jumps.
  HoppingController ctrl(leg_, p_.controller(), Estimates::Zero(p_.profile_samples));
  sea_leg::State x = StartApex(leg_, p_.controller(), p_.start_clearance);
  for (int j = 0; j < p_.adapt_jumps; ++j) {
    const HopResult r = SimulateHop(leg_, x, &ctrl, opt_);
    if (!r.status.ok()) {
      build_status_ = Status::Fail(
          r.status.code, "sea_leg: adaptation jump " + std::to_string(j) + ": " + r.status.message);
      break;
    }
    ctrl.Adapt();
    x = r.apex;
  }
  est_ = std::make_shared<const Estimates>(ctrl.estimates());
}

const models::ModelInfo& SeaLegModel::Describe() {
  using models::StandardOutput;
  static const models::ModelInfo i = {
      "sea_leg",
      "articulated series-elastic leg, vertical body, stick/slip ground, three-phase open-loop "
      "controller with adaptive estimates (Hutter, Remy & Siegwart)",
      {{"y", "m", "hip (body) height at apex"},
       {"gamma_h", "rad", "thigh angle from the downward vertical at apex"},
       {"gamma_k", "rad", "knee flexion at apex"},
       {"gamma_h_dot", "rad/s", "gamma_H' at apex"},
       {"gamma_k_dot", "rad/s", "gamma_K' at apex"},
       {"phi_h", "rad", "hip motor angle at apex"},
       {"omega_h", "rad/s", "hip motor velocity at apex"},
       {"phi_k", "rad", "knee motor angle at apex"},
       {"omega_k", "rad/s", "knee motor velocity at apex"}},
      {},
      {
          {"slip_distance", "m", "foot x at the last lift-off minus at the first touch-down"},
          {"peak_slip_speed", "m/s", "largest |x_fp'| while sliding"},
          {"impact_ratio", "1", "Lambda_T / Lambda_N of the touch-down impact (eq. 11)"},
          {"sliding_impact", "1", "1 if the touch-down impulse left the friction cone"},
          {"impact_loss", "J", "kinetic energy lost in impacts"},
          {"motor_work", "J", "work of the motors on the leg"},
          {"damp_loss", "J", "energy lost in the spring dampers"},
          {"friction_loss", "J", "energy lost to sliding friction"},
          {"events", "1", "engine events in the step (samples and contact switches)"},
          {"apex_clearance", "m", "foot height above the ground at the next apex"},
      },
      unsigned(StandardOutput::kStepTime) | unsigned(StandardOutput::kTdTime) |
          unsigned(StandardOutput::kStanceTime),
      {},
  };
  return i;
}

sea_leg::State SeaLegModel::FromSection(const models::Vec& s) {
  sea_leg::State x{};
  const int idx[] = {kY, kGh, kGk, kGhd, kGkd, kPhiH, kOmH, kPhiK, kOmK};
  for (int i = 0; i < 9; ++i) x[idx[i]] = s[i];
  return x;
}

models::Vec SeaLegModel::ToSection(const sea_leg::State& x) {
  models::Vec s(9);
  s << x[kY], x[kGh], x[kGk], x[kGhd], x[kGkd], x[kPhiH], x[kOmH], x[kPhiK], x[kOmK];
  return s;
}

models::MapResult SeaLegModel::Map(const models::Vec& s, const models::Vec& u,
                                   models::Trajectory* traj) const {
  (void)u;
  models::MapResult r;
  r.extras.assign(kNumExtras, models::MapResult::kNaN);
  if (!build_status_.ok()) {
    r.status = build_status_;
    return r;
  }
  if (s.size() != 9) throw std::invalid_argument("sea_leg: section state has 9 components");
  const sea_leg::State x0 = FromSection(s);
  if (leg_.Foot(x0[kY], x0[kGh], x0[kGk])[1] <= p_.ground_height) {
    r.status = Status::Fail(Outcome::kNoTouchdown, "sea_leg: foot at or below the ground at apex");
    return r;
  }
  HoppingController ctrl(leg_, p_.controller(), *est_);
  HopSampler sampler;
  if (traj != nullptr) {
    traj->names = {"y",     "gamma_h", "gamma_k", "ydot",    "gamma_h_dot", "gamma_k_dot",
                   "phi_h", "omega_h", "phi_k",   "omega_k", "x_fp"};
    sampler = [&](int d, double t, const sea_leg::State& x) {
      traj->t.push_back(t);
      std::vector<double> row(x.begin(), x.begin() + kWMotor);
      row.push_back(leg_.Foot(x[kY], x[kGh], x[kGk])[0]);
      traj->x.push_back(std::move(row));
      traj->domain.push_back(d);
    };
  }
  const HopResult h = SimulateHop(leg_, x0, &ctrl, opt_, sampler);
  r.rhs_evals = h.rhs_evals;
  r.td_time = h.td_time;
  r.stance_time = h.stance_time;
  r.extras[kSlipDistance] = h.slip_distance;
  r.extras[kPeakSlipSpeed] = h.peak_slip_speed;
  r.extras[kImpactRatio] = h.impact_lambda_t / h.impact_lambda_n;
  r.extras[kSlidingImpact] = h.touchdowns > 0 ? double(h.sliding_impact) : models::MapResult::kNaN;
  r.extras[kImpactLoss] = h.impact_loss;
  r.extras[kEvents] = h.events;
  if (!h.status.ok()) {
    r.status = h.status;
    return r;
  }
  r.status = Status::Ok();
  r.step_time = h.step_time;
  r.next = ToSection(h.apex);
  r.extras[kMotorWork] = h.apex[kWMotor];
  r.extras[kDampLoss] = h.apex[kEDamp];
  r.extras[kFrictionLoss] = h.apex[kEFric];
  r.extras[kApexClearance] = leg_.Foot(h.apex[kY], h.apex[kGh], h.apex[kGk])[1] - p_.ground_height;
  return r;
}

}  // namespace hopstab::sea_leg
