// The series-elastic leg as a hopstab model: the apex-to-apex map of the open-loop hop with
// the controller's estimates frozen after `adapt_jumps` adaptation iterations (the converged
// open-loop hop whose return map, fixed point and eigenvalues the generic analyses compute).
//
// Section (apex: body y' = 0 in flight, after a lift-off): the continuous state without y' and
// the energy integrals, s = [y, gamma_H, gamma_K, gamma_H', gamma_K', phi_H, omega_H, phi_K,
// omega_K]. The sample clock restarts at each apex and the servos start on the landing-pose
// command (at apex the controller has held it for longer than the delay in every hop seen).
// Inputs: none. Standard outputs: step, touch-down and stance time (1-D: no step length).
//
// The map is piecewise smooth: the controller acts on samples, so a state change that moves
// touch-down detection (eq. 12) or the take-off transition (eq. 7) across a sample boundary
// changes the map by a finite amount. Finite-difference Jacobians with steps far below one
// sample's worth of motion see one piece.
#pragma once

#include <memory>

#include "models/model.hpp"
#include "models/spec.hpp"
#include "packages/sea_leg/controller.hpp"
#include "packages/sea_leg/hop.hpp"

namespace hopstab::sea_leg {

// Everything a job sets: the leg, its controller, and how the model's estimates are made.
struct SeaLegModelParams : SeaLegParams, ControllerParams {
  int adapt_jumps = 20;          // adaptation iterations (eq. 4) from zero estimates at build
  double start_clearance = 0.1;  // foot clearance of the standard starting apex [m]
  static const models::ParamSpecBinder<SeaLegModelParams>& Spec();
  const SeaLegParams& leg() const { return *this; }
  const ControllerParams& controller() const { return *this; }
};

// The standard starting apex: landing pose, motors on it, at rest, foot `clearance` above the
// nominal ground.
State StartApex(const SeaLeg& leg, const ControllerParams& c, double clearance);

class SeaLegModel : public models::Model {
 public:
  enum Extra {
    kSlipDistance = 0,
    kPeakSlipSpeed,
    kImpactRatio,
    kSlidingImpact,
    kImpactLoss,
    kMotorWork,
    kDampLoss,
    kFrictionLoss,
    kEvents,
    kApexClearance,
    kNumExtras
  };
  SeaLegModel(const SeaLegModelParams& p, const hybrid::IntegratorOptions& opt);
  static const models::ModelInfo& Describe();
  const models::ModelInfo& Info() const override { return Describe(); }
  int HeightIndex() const override { return 0; }
  models::Vec NominalInput() const override { return models::Vec(0); }
  models::MapResult Map(const models::Vec& s, const models::Vec& u,
                        models::Trajectory* traj = nullptr) const override;

  const SeaLegModelParams& params() const { return p_; }
  const SeaLeg& leg() const { return leg_; }
  const hybrid::IntegratorOptions& integrator() const { return opt_; }
  const Estimates& estimates() const { return *est_; }
  const Status& build_status() const { return build_status_; }
  // Engine state of a section state, and back.
  static sea_leg::State FromSection(const models::Vec& s);
  static models::Vec ToSection(const sea_leg::State& x);

 private:
  SeaLegModelParams p_;
  hybrid::IntegratorOptions opt_;
  SeaLeg leg_;
  std::shared_ptr<const Estimates> est_;
  Status build_status_;  // a failed adaptation at build: every Map reports it
};

}  // namespace hopstab::sea_leg
