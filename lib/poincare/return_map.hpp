// The return map seen by the Poincare algorithms: s -> F(s, u) of one model with a fixed
// input, plus finite-difference Jacobians of it.
#pragma once

#include "models/model.hpp"
#include "poincare/options.hpp"

namespace hopstab::poincare {

using models::Mat;
using models::Vec;

struct JacobianResult {
  Status status;
  Mat A;  // dF/ds (n x n)
  Mat B;  // dF/du (n x m), filled only when asked for
};

// Central differences, h_i = fd_step * max(1, |x_i|) (poincare/options.hpp). With
// `with_input`, also dF/du. Fails with the status of the first map that fails.
JacobianResult MapJacobian(const models::Model& m, const Vec& s, const Vec& u, double fd_step,
                           bool with_input = false);

}  // namespace hopstab::poincare
