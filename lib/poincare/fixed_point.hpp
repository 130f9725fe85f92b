// Fixed points of the return map by Newton's method, with neutral directions handled
// explicitly: the pinned components of s stay at their initial values and the residual is
// F(s) - s on the other components. For a map with one conserved quantity this is the usual
// "fix the apex height, solve for the speed": on the level set of the conserved quantity,
// F_i(s) = s_i on the free components implies it on the pinned one.
//
// The Newton Jacobian is the model's exact one where it has one (one variational map per
// iterate, no extra maps), else forward differences from the residual.
#pragma once

#include <vector>

#include "poincare/return_map.hpp"

namespace hopstab::poincare {

struct FixedPointResult {
  Status status;  // kOk, kNoConvergence, kSingular, or the map's failure
  Vec s;          // the fixed point (or the last iterate)
  int iterations = 0;
  double residual = 0.0;  // max-norm of F(s) - s over all components at s
  // dF/ds at s, when Newton used the model's exact Jacobian (NewtonOptions::jacobian = auto
  // and Model::HasExactJacobian); empty otherwise. Computed with the residual at s, so the
  // stability analysis gets the Jacobian at the fixed point without another map.
  Mat jacobian;
};

FixedPointResult FindFixedPoint(const models::Model& m, const Vec& s0, const Vec& u,
                                const std::vector<int>& pinned, const NewtonOptions& opt);

}  // namespace hopstab::poincare
