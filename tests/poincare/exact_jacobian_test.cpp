// Exact return-map Jacobians (issue 17) against physical laws and against the finite-
// difference step-size sweep: where central differences lose digits (truncation for large h,
// integrator noise / h for small h), the exact value sits at the bottom of the V.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "packages/slip/slip.hpp"
#include "packages/tslip/tslip.hpp"
#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"
#include "poincare/return_map.hpp"

namespace hopstab::poincare {
namespace {

hybrid::IntegratorOptions Tol(double tol) {
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = tol;
  return o;
}

models::SlipModel Slip(double tol) {
  models::SlipParams p;
  p.k = 20 * p.mass * p.g / p.l0;
  p.theta_td = 112 * M_PI / 180;
  return models::SlipModel(p, Tol(tol));
}

models::TslipModel Tslip(double tol) {
  models::TslipParams p;
  p.k = 10 * p.mass * p.g / p.l0;
  p.r_vpp = 0.08;
  return models::TslipModel(p, Tol(tol));
}

double RelErr(const Mat& a, const Mat& ref) {
  return (a - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff());
}

// Energy conservation (SLIP): the energy gradient w = (g, xdot) is a left eigenvector with
// eigenvalue 1 at every apex, not only at fixed points: E(F(s)) = E(s) => w(F(s))^T J = w(s)^T.
TEST(ExactJacobian, SlipConservesEnergyToFirstOrder) {
  const models::SlipModel m = Slip(1e-12);
  Vec s(2);
  s << 1.15, 3.5;
  Mat A, B;
  const models::MapResult r = m.MapWithJacobian(s, m.NominalInput(), &A, &B);
  ASSERT_TRUE(r.status.ok());
  const Vec w0 = m.NeutralLeftVectors(s, m.NominalInput())[0];
  const Vec w1 = m.NeutralLeftVectors(r.next, m.NominalInput())[0];
  EXPECT_LT((A.transpose() * w1 - w0).norm() / w0.norm(), 1e-9);
  // The leg angle does no work: dE/dtheta = w1^T dF/dtheta = 0.
  EXPECT_LT(std::fabs(w1.dot(B.col(0))), 1e-9 * w1.norm());
}

// TSLIP at the symmetric hop with gamma = 0: the mirror symmetry makes dF/ds block diagonal,
// diag(1, A) (eq. 7), and dF/dgamma has no height component.
TEST(ExactJacobian, TslipBlockStructureOfEq7) {
  const models::TslipModel m = Tslip(1e-12);
  Vec s(4);
  s << 1.125, M_PI / 2, 0.0, 0.0;
  Mat A, B;
  ASSERT_TRUE(m.MapWithJacobian(s, m.NominalInput(), &A, &B).status.ok());
  EXPECT_NEAR(A(0, 0), 1.0, 1e-9);
  for (int j = 1; j < 4; ++j) {
    EXPECT_NEAR(A(0, j), 0.0, 1e-9);
    EXPECT_NEAR(A(j, 0), 0.0, 1e-9);
  }
  EXPECT_NEAR(B(0, 0), 0.0, 1e-9);
}

// The sweep: central differences at h = 1e-2 ... 1e-9 against the exact Jacobian at rtol
// 1e-10 (the stability maps' setting). Prints the table for docs/PERFORMANCE.md.
template <class M>
void Sweep(const char* name, const M& m, const Vec& s) {
  const Vec u = m.NominalInput();
  Mat A;
  ASSERT_TRUE(m.MapWithJacobian(s, u, &A, nullptr).status.ok());
  double best = 1e300, at_large = 0, at_small = 0;
  std::printf("FD step sweep, %s at rtol = atol = 1e-10 (max |J_fd - J_exact| / max(1, |J|))\n",
              name);
  for (int e = 2; e <= 9; ++e) {
    const double h = std::pow(10.0, -e);
    const JacobianResult fd = MapJacobianFd(m, s, u, h);
    ASSERT_TRUE(fd.status.ok());
    const double err = RelErr(fd.A, A);
    std::printf("  h = 1e-%d  %.2e\n", e, err);
    best = std::min(best, err);
    if (e == 2) at_large = err;
    if (e == 9) at_small = err;
  }
  // Agreement at the best step, and the V: both ends lose at least a digit.
  EXPECT_LT(best, 1e-5);
  EXPECT_GT(at_large, 10 * best);
  EXPECT_GT(at_small, 10 * best);
}

TEST(ExactJacobian, FiniteDifferenceStepSweep) {
  Vec s2(2);
  s2 << 1.15, 3.5;
  Sweep("slip", Slip(1e-10), s2);
  Vec s4(4);
  s4 << 1.125, 80 * M_PI / 180, 0.5, 0.2;
  Sweep("tslip", Tslip(1e-10), s4);
}

// Newton with exact Jacobians finds the fixed point the finite-difference Newton finds.
TEST(ExactJacobian, NewtonAgreesWithFiniteDifferenceNewton) {
  const models::TslipModel m = Tslip(1e-10);
  Vec s0(4);
  s0 << 1.125, M_PI / 2 + 0.05, 0.1, 0.1;
  NewtonOptions exact, fd;
  fd.jacobian = JacobianMethod::kFiniteDifference;
  const FixedPointResult a = FindFixedPoint(m, s0, m.NominalInput(), m.DefaultPinned(), exact);
  const FixedPointResult b = FindFixedPoint(m, s0, m.NominalInput(), m.DefaultPinned(), fd);
  ASSERT_TRUE(a.status.ok());
  ASSERT_TRUE(b.status.ok());
  EXPECT_LT((a.s - b.s).cwiseAbs().maxCoeff(), 1e-9);
  ASSERT_EQ(a.jacobian.rows(), 4);
  EXPECT_EQ(b.jacobian.size(), 0);
  EXPECT_LE(a.iterations, b.iterations);
  // Same stability answer to 1e-8: lambda_max from the exact Jacobian at s* vs central
  // differences at the FD fixed point (issue 17's acceptance for the trunk-SLIP benchmark).
  const JacobianResult jb = MapJacobianFd(m, b.s, m.NominalInput(), fd.fd_step);
  ASSERT_TRUE(jb.status.ok());
  const Spectrum sa = ComputeSpectrum(a.jacobian, m.NeutralLeftVectors(a.s, m.NominalInput()));
  const Spectrum sb = ComputeSpectrum(jb.A, m.NeutralLeftVectors(b.s, m.NominalInput()));
  std::printf("lambda_max exact %.12f, finite differences %.12f\n", sa.lambda_max, sb.lambda_max);
  EXPECT_GT(sa.lambda_max, 0.01);
  EXPECT_NEAR(sa.lambda_max, sb.lambda_max, 1e-8);
}

}  // namespace
}  // namespace hopstab::poincare
