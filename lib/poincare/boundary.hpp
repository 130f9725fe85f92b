// Stability boundaries between two neighbouring parameter values: where the largest effective
// eigenvalue modulus of a fixed point crosses 1 (issue 17). The crossing is bracketed by two
// solved fixed points on either side and narrowed on the parameter through the caller's
// fixed-point solver; its type is read from the critical eigenvalue at the crossing:
//   fold (saddle-node / transcritical / pitchfork): a real eigenvalue through +1,
//   period doubling (flip): a real eigenvalue through -1,
//   Neimark-Sacker: a complex-conjugate pair through the unit circle.
// Kuznetsov, Elements of Applied Bifurcation Theory, ch. 4 (fixed points of maps).
#pragma once

#include <complex>
#include <functional>
#include <limits>

#include "common/param_binder.hpp"
#include "common/params.hpp"

namespace hopstab::poincare {

// Codes stored in the stability analysis' boundary_type field (docs/SCHEMA.md).
enum class BoundaryType : int {
  kJump = 0,  // stability changes between the neighbours but not by a continuous crossing
              // (the fixed point jumps to another branch, or the solver fails inside the bracket)
  kFold = 1,
  kPeriodDoubling = -1,
  kNeimarkSacker = 2,
};

struct BoundaryOptions {
  // The bracket is narrowed until narrower than this fraction of the neighbours' spacing.
  double tol = 1e-6;
  // Fixed-point solves per crossing at most (each one Newton run).
  int max_evals = 60;
  // A crossing needs |lambda_max - 1| above this at both neighbours: where lambda_max is 1 to
  // within the integrator's noise (a neutral direction the model does not declare, e.g. the
  // trunk-SLIP's decoupled pitch at r_VPP = 0), its sign is noise, not a boundary.
  double margin = 1e-6;
  // |lambda_max - 1| at the located crossing above this: not a continuous crossing (kJump).
  double jump_tol = 1e-4;
  // The critical eigenvalue counts as complex (Neimark-Sacker) when |Im| > this * |lambda|.
  double complex_tol = 1e-6;

  // boundary_tol, boundary_max_evals, boundary_margin (the [analysis] keys), each bound to
  // its member.
  static const ParamSpecBinder<BoundaryOptions>& Spec();
  static const ParamTable& Table();
  static BoundaryOptions FromParams(const ParamSet& p);
};

// One solved fixed point at a parameter value: ok, lambda_max - 1, the dominant effective
// eigenvalue (the one of largest modulus).
struct BoundarySample {
  bool ok = false;
  double g = 0.0;
  std::complex<double> critical;
};

// Default-constructed: none located.
struct Boundary {
  // The parameter at the crossing, and as the fraction of the way from pa to pb (NaN when
  // none was located).
  double value = std::numeric_limits<double>::quiet_NaN();
  double offset = std::numeric_limits<double>::quiet_NaN();
  BoundaryType type = BoundaryType::kJump;
  std::complex<double> critical{std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::quiet_NaN()};  // dominant one there
  int evals = 0;                                                            // solves spent
};

// True when a and b are both solved and lambda_max - 1 changes sign between them, by more
// than opt.margin on each side.
bool Crosses(const BoundarySample& a, const BoundarySample& b, const BoundaryOptions& opt);

// Locates the crossing between parameter values pa and pb (Crosses(a, b, opt) must hold) with
// `solve` (the fixed point at a parameter value; it may remember the last solution to start
// the next Newton run from, the order of calls being deterministic). The bracket always holds
// the crossing: regula falsi with the Illinois modification (superlinear on a smooth
// lambda_max: Dowell & Jarratt 1971), a bisection step where the interpolated point leaves
// the bracket or its solve fails; it ends when the bracket, or the last step, is narrower than
// opt.tol times |pb - pa|.
Boundary LocateBoundary(double pa, const BoundarySample& a, double pb, const BoundarySample& b,
                        const std::function<BoundarySample(double)>& solve,
                        const BoundaryOptions& opt);

// The type of a crossing from its critical eigenvalue.
BoundaryType TypeOf(std::complex<double> critical, const BoundaryOptions& opt);

}  // namespace hopstab::poincare
