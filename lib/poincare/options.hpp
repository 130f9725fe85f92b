// Options of the Poincare layer: fixed-point Newton and finite-difference Jacobians.
// Settable from the job file's [analysis] section; written to the result file.
#pragma once

#include "common/param_binder.hpp"
#include "common/params.hpp"

namespace hopstab::poincare {

// Where Jacobians of the map come from: kAuto = the model's exact ones (Model::
// HasExactJacobian, variational equations) when it has them, else central differences;
// kFiniteDifference = always differences (the pre-issue-17 method, for comparisons).
enum class JacobianMethod : int { kAuto = 0, kFiniteDifference = 1 };

struct NewtonOptions {
  // Converged when the max-norm of the residual F(s) - s (unpinned components) is below this.
  double tol = 1e-10;
  int max_iter = 30;
  // Relative finite-difference step for the Newton Jacobian and the return-map Jacobian:
  // h_i = fd_step * max(1, |s_i|). Central differences have error O(h^2) + O(eps_map / h);
  // with maps accurate to ~1e-10 (rtol 1e-10..1e-12) h = 1e-5 balances the two.
  double fd_step = 1e-5;
  // Largest Newton step, relative to max(1, |s|) (a crude trust region).
  double max_step = 0.5;
  // A fixed point is stable when lambda_max < 1 - stability_margin.
  double stability_margin = 0.0;
  // Jacobians for Newton and for the reported return-map Jacobian.
  JacobianMethod jacobian = JacobianMethod::kAuto;

  // newton_*, fd_step, stability_margin, jacobian_method (the [analysis] keys), each bound
  // to its member.
  static const ParamSpecBinder<NewtonOptions>& Spec();
  static const ParamTable& Table();
  static NewtonOptions FromParams(const ParamSet& p);
};

}  // namespace hopstab::poincare
