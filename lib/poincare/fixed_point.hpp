// Fixed points of the return map by Newton's method, with neutral directions handled
// explicitly: the pinned components of s stay at their initial values and the residual is
// F(s) - s on the other components. For a map with one conserved quantity this is the usual
// "fix the apex height, solve for the speed": on the level set of the conserved quantity,
// F_i(s) = s_i on the free components implies it on the pinned one.
#pragma once

#include <vector>

#include "poincare/return_map.hpp"

namespace hopstab::poincare {

struct FixedPointResult {
  Status status;  // kOk, kNoConvergence, kSingular, or the map's failure
  Vec s;          // the fixed point (or the last iterate)
  int iterations = 0;
  double residual = 0.0;  // max-norm of F(s) - s over all components at s
};

FixedPointResult FindFixedPoint(const models::Model& m, const Vec& s0, const Vec& u,
                                const std::vector<int>& pinned, const NewtonOptions& opt);

}  // namespace hopstab::poincare
