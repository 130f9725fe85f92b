// Eigenvalues of a return-map Jacobian, and the effective ones that decide stability.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <vector>

#include "poincare/return_map.hpp"

namespace hopstab::poincare {

using CVec = Eigen::VectorXcd;

struct Spectrum {
  CVec all;                 // every eigenvalue of J, sorted by decreasing modulus
  CVec effective;           // eigenvalues of J restricted to the non-neutral subspace, same order
  double lambda_max = 0.0;  // largest |effective eigenvalue|
};

// `neutral` are left eigenvectors w of J with eigenvalue 1 (Model::NeutralLeftVectors).
// Because w^T J = w^T, J maps ker(w^T) into itself; the effective eigenvalues are those of
// Q^T J Q with Q an orthonormal basis of the common kernel. This removes exactly one
// eigenvalue 1 per neutral direction without guessing which computed eigenvalue it is.
Spectrum ComputeSpectrum(const Mat& J, const std::vector<Vec>& neutral);

}  // namespace hopstab::poincare
