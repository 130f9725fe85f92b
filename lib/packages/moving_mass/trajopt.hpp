// Analyses of the moving-mass hopper's optimal hops (Ambrose & Ames, sec. III). Both need the
// `moving_mass` model.
//
// `trajopt`: the optimal hops (eq. 8) for a list of foot clearances h_f = linspace(h_f_first,
//   h_f_last, n_clearances), solved in order inside ONE grid point, each warm-started from the
//   previous one (so results do not depend on the thread count); the grid runs over the model
//   (e.g. model.springs = 1, 2). Per clearance: F_max, E_MECH (eq. 9), E_ELEC (eq. 10 with
//   P = u y' + u^2 / K_m^2), the passive loss (apex energy lost in a hop with u = 0; for the
//   single spring with the mover resting on an end stop, i.e. held to the body), the
//   efficiencies eta = passive loss / E (the paper: "compared to the amount of energy lost in
//   the system when the actuator provided zero force"), the phase durations, a check that
//   the played-back force returns the hybrid simulator to the apex, and the trajectories on
//   the collocation points (time from apex, q, q', u, domain 1..4; NaN padded).
//
// `trajopt_stability`: the optimal hop at one clearance h_f, its force played back open loop
//   with time reset at touch-down (plus the model's PD on y when pd_kp, pd_kd > 0), the fixed
//   point of that apex map (Newton from the optimiser's apex), its Jacobian (central
//   differences), eigenvalues and lambda_max (sec. III-B), and the apex-height history of
//   n_hops hops from the fixed point raised by perturb_z.
#pragma once

#include "analyses/analysis.hpp"
#include "packages/moving_mass/trajopt_hop.hpp"
#include "poincare/options.hpp"

namespace hopstab::analyses {

class TrajoptAnalysis : public Analysis {
 public:
  static constexpr int kMaxPhases = 4;
  TrajoptAnalysis(const ParamSet& base, const control::TrajOptOptions& opt);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }
  // One optimisation per clearance, each with its own opt_status: a failed clearance is data.
  bool KeepsPartialResults() const override { return true; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  control::TrajOptOptions opt_;
  size_t n_h_ = 0, n_pts_ = 0;
  std::vector<FieldSpec> fields_;
};

class TrajoptStabilityAnalysis : public Analysis {
 public:
  TrajoptStabilityAnalysis(const ParamSet& base, const control::TrajOptOptions& opt,
                           const poincare::NewtonOptions& newton);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  control::TrajOptOptions opt_;
  poincare::NewtonOptions newton_;
  size_t n_hops_ = 0;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
