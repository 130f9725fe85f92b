// The model interface every analysis works through: an apex-to-apex return map on a named
// Poincare section, with named inputs, plus what the stability analysis needs to know about
// the map's neutral directions.
//
// A model is immutable after construction (parameters and integrator options only, no
// scratch), so one instance may be used from many threads; every call owns its workspace.
// Models are constructed per grid point by their registry entry (models/registry.hpp).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "common/params.hpp"
#include "common/status.hpp"
#include "hybrid/options.hpp"

namespace hopstab::models {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

// A named, unit-carrying component (of the section state, the input, or the map's extras).
struct Component {
  std::string name;
  std::string unit;
  std::string doc;
};

// A sampled continuous trajectory over one map step (for time histories). Filled only when
// the caller passes one; `names` are the continuous state's components.
struct Trajectory {
  std::vector<std::string> names;
  std::vector<double> t;               // time since the map started [s]
  std::vector<std::vector<double>> x;  // one row per sample, in `names` order
  std::vector<int> domain;             // domain index of each sample
};

struct MapResult {
  Status status;  // kOk, or why the step failed
  Vec next;       // next section state (valid when status.ok())
  // Model-specific scalars of the step, in the order of Model::Extras() (touch-down and
  // take-off states and times, ...). NaN where not reached.
  std::vector<double> extras;
  long rhs_evals = 0;  // right-hand-side evaluations spent (for benchmarks)
};

class Model {
 public:
  virtual ~Model() = default;

  virtual const std::string& Name() const = 0;
  // Section state components (e.g. y, xdot for SLIP; y, phi, xdot, phidot for TSLIP).
  virtual const std::vector<Component>& State() const = 0;
  // Inputs chosen at each apex (e.g. theta_td); may be empty.
  virtual const std::vector<Component>& Inputs() const = 0;
  // Extra scalars reported by Map(), in order.
  virtual const std::vector<Component>& Extras() const = 0;
  // Input used when the analysis does not choose one (from the model's parameters).
  virtual Vec NominalInput() const = 0;

  // One apex-to-apex step: s_{k+1} = F(s_k, u_k). Failures are data: status says why.
  // `traj`, when not null, receives samples of the continuous trajectory.
  virtual MapResult Map(const Vec& s, const Vec& u, Trajectory* traj = nullptr) const = 0;

  // Neutral directions of the map for the stability analysis. Each returned w is a left
  // eigenvector of the Jacobian with eigenvalue 1 (the gradient of a conserved quantity, or a
  // row of a block structure that makes a coordinate neutral); the effective eigenvalues are
  // those of J restricted to the intersection of the kernels of the w's (poincare/eigen.hpp).
  virtual std::vector<Vec> NeutralLeftVectors(const Vec& s, const Vec& u) const {
    (void)s;
    (void)u;
    return {};
  }
  // Section components held fixed by the fixed-point search, one per neutral direction
  // (e.g. {index of y} for the energy-conserving SLIP).
  virtual std::vector<int> DefaultPinned() const { return {}; }
};

}  // namespace hopstab::models
