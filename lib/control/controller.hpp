// The controller interface: at each apex, choose the model's input from the section state.
// Used by closed-loop analyses (response histories, recovery-step counts, convergence
// histories) for every model: dead-beat / LQR on the VPP angle (TSLIP), one-step apex
// control and foothold planning (active SLIP), ...
//
// Controllers are immutable after construction; Decide() may be called concurrently for
// different grid points. Per-run state (e.g. an adaptive estimate) lives in ControllerState,
// owned by the caller.
#pragma once

#include <memory>
#include <vector>

#include "common/status.hpp"
#include "models/model.hpp"

namespace hopstab::control {

using models::Vec;

// Mutable per-trajectory state of a controller (adaptive estimates, the desired apex, ...).
struct ControllerState {
  Vec memory;    // controller-defined
  int step = 0;  // apex index k
};

// What one decision cost (for the controllers the papers time).
struct DecisionInfo {
  int iterations = 0;       // optimiser iterations (0 for a gain law)
  double wall_seconds = 0;  // wall time of the decision (provenance-only: not deterministic)
  double cost = 0;          // objective value where there is one
};

class Controller {
 public:
  virtual ~Controller() = default;
  // Initial per-trajectory state for a run starting at apex `s0`.
  virtual ControllerState Start(const models::Model& m, const Vec& s0) const {
    (void)m;
    (void)s0;
    return {};
  }
  // Input for the step from apex `s`.
  virtual Status Decide(const models::Model& m, const Vec& s, ControllerState& st, Vec* u,
                        DecisionInfo* info) const = 0;
};

}  // namespace hopstab::control
