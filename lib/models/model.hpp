// The model interface every analysis works through: an apex-to-apex return map on a named
// Poincare section, with named inputs, typed standard outputs, typed capabilities
// (models/capabilities.hpp), plus what the stability analysis needs to know about the map's
// neutral directions.
//
// A model is immutable after construction (parameters and integrator options only, no
// scratch), so one instance may be used from many threads; every call owns its workspace.
// Models live in packages (lib/packages/<name>/) and are constructed per grid point by their
// package's entry; nothing outside a package sees its concrete type (docs/CONTRACTS.md).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "common/params.hpp"
#include "common/status.hpp"
#include "hybrid/options.hpp"
#include "models/capabilities.hpp"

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

// The standard outputs of one step, as typed members of MapResult (closed loops, foothold
// planning and the map analysis use them; a model says which it reports).
enum class StandardOutput : unsigned {
  kStepTime = 1u << 0,    // apex -> next apex [s]
  kTdTime = 1u << 1,      // apex -> touch-down [s]
  kStanceTime = 1u << 2,  // touch-down -> take-off [s]
  kStepLength = 1u << 3,  // apex -> next apex horizontal travel [m]
};
struct StandardOutputInfo {
  StandardOutput which;
  Component component;  // the map analysis' field name, unit and doc
};
// Every standard output in declaration order (name, unit, doc).
const std::vector<StandardOutputInfo>& StandardOutputs();

struct MapResult {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Status status;  // kOk, or why the step failed
  Vec next;       // next section state (valid when status.ok())
  // Standard outputs; NaN where not reached or not reported by the model.
  double step_time = kNaN;
  double td_time = kNaN;
  double stance_time = kNaN;
  double step_length = kNaN;
  // Model-specific scalars of the step, in the order of Model::Extras() (touch-down and
  // take-off states, ...). NaN where not reached.
  std::vector<double> extras;
  long rhs_evals = 0;  // right-hand-side evaluations spent (for benchmarks)

  double Standard(StandardOutput o) const;
};

// What a package declares about its model once: the job file's name, a one-line doc, the
// section state, inputs, extras, the standard outputs it reports and its capabilities.
struct ModelInfo {
  std::string name;
  std::string doc;
  std::vector<Component> state;
  std::vector<Component> inputs;
  std::vector<Component> extras;
  unsigned standard_outputs = 0;  // bit set over StandardOutput
  CapabilitySet capabilities;

  bool Reports(StandardOutput o) const { return (standard_outputs & unsigned(o)) != 0; }
};

class Model {
 public:
  virtual ~Model() = default;

  // The package's declaration (wrappers such as control::MapView forward their plant's).
  virtual const ModelInfo& Info() const = 0;
  const std::string& Name() const { return Info().name; }
  // Section state components (e.g. y, xdot for SLIP; y, phi, xdot, phidot for TSLIP).
  const std::vector<Component>& State() const { return Info().state; }
  // Inputs chosen at each apex (e.g. theta_td); may be empty.
  const std::vector<Component>& Inputs() const { return Info().inputs; }
  // Extra scalars reported by Map(), in order.
  const std::vector<Component>& Extras() const { return Info().extras; }
  // Index of the apex height in the section state, or -1 (terrain perturbations need it).
  virtual int HeightIndex() const { return -1; }
  // Input used when the analysis does not choose one (from the model's parameters).
  virtual Vec NominalInput() const = 0;
  // Bounds an input optimiser uses unless the job sets its own (default: unbounded).
  virtual void DefaultInputBounds(Vec* lower, Vec* upper) const;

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

  // Exact first derivatives of the map (issue 17): the variational equations integrated with
  // the state, saltation corrections at the guards, the analytic flight phases and the
  // return-time correction at the section (hybrid/sensitivity.hpp). A model that has them
  // overrides both; poincare::MapJacobian uses them when present and finite differences
  // otherwise, so analyses stay model-agnostic.
  virtual bool HasExactJacobian() const { return false; }
  // Map(s, u) (the same value, bit for bit) plus dF/ds (n x n) into *dFds and, when dFdu is
  // not null, dF/du (n x m). The matrices are set only when the status is ok. The default
  // fails with kInternalError: callers ask HasExactJacobian() first.
  virtual MapResult MapWithJacobian(const Vec& s, const Vec& u, Mat* dFds, Mat* dFdu) const;

  // Typed capabilities (models/capabilities.hpp): the interface, or null when the model does
  // not implement it. Info().capabilities says the same (the conformance test checks).
  virtual const ApproximateStanceMap* AsApproximateStanceMap() const { return nullptr; }
  virtual const VppPosture* AsVppPosture() const { return nullptr; }
  virtual const FootPlacement* AsFootPlacement() const { return nullptr; }
};

}  // namespace hopstab::models
