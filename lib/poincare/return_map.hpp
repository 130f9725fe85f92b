// The return map seen by the Poincare algorithms: s -> F(s, u) of one model with a fixed
// input, plus its Jacobians: exact ones from the model (variational equations, issue 17)
// where it has them, central differences otherwise.
#pragma once

#include "models/model.hpp"
#include "poincare/options.hpp"

namespace hopstab::poincare {

using models::Mat;
using models::Vec;

struct JacobianResult {
  Status status;
  Mat A;               // dF/ds (n x n)
  Mat B;               // dF/du (n x m), filled only when asked for
  bool exact = false;  // from the model's variational equations (else central differences)
};

// dF/ds (and with `with_input` dF/du): the model's exact Jacobian when it has one and
// `method` is kAuto, else central differences with step fd_step (MapJacobianFd).
JacobianResult MapJacobian(const models::Model& m, const Vec& s, const Vec& u, double fd_step,
                           bool with_input = false, JacobianMethod method = JacobianMethod::kAuto);

// Central differences, h_i = fd_step * max(1, |x_i|) (poincare/options.hpp). With
// `with_input`, also dF/du. Fails with the status of the first map that fails.
JacobianResult MapJacobianFd(const models::Model& m, const Vec& s, const Vec& u, double fd_step,
                             bool with_input = false);

// Does `method` give exact Jacobians for this model?
inline bool UsesExactJacobian(const models::Model& m, JacobianMethod method) {
  return method == JacobianMethod::kAuto && m.HasExactJacobian();
}

}  // namespace hopstab::poincare
