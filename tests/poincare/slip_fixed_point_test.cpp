// Fixed points, Jacobians and spectra on the passive SLIP, checked against physical laws.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "packages/slip/slip.hpp"
#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"

namespace hopstab::poincare {
namespace {

constexpr double kDeg = M_PI / 180.0;

models::SlipModel Model(double gamma, double theta_deg, double tol = 1e-12) {
  models::SlipParams p;
  p.k = gamma * p.mass * p.g / p.l0;
  p.theta_td = theta_deg * kDeg;
  p.l_min = 0.1;
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = tol;
  return models::SlipModel(p, o);
}

TEST(SlipFixedPoint, SymmetricHopFoundByNewtonAndReturnedTo1e10) {
  models::SlipModel m = Model(20, 112);
  Vec s0(2);
  s0 << 1.2, 4.0;
  NewtonOptions opt;
  FixedPointResult fp = FindFixedPoint(m, s0, m.NominalInput(), m.DefaultPinned(), opt);
  ASSERT_TRUE(fp.status.ok()) << fp.status.message;
  EXPECT_DOUBLE_EQ(fp.s[0], 1.2);  // the pinned coordinate stays put
  models::MapResult r = m.Map(fp.s, m.NominalInput());
  ASSERT_TRUE(r.status.ok());
  EXPECT_LT((r.next - fp.s).cwiseAbs().maxCoeff(), 1e-10);
  // A periodic passive hop is symmetric: the take-off angle mirrors the touch-down angle
  // (time reversal of the conservative stance), so theta_to = 180 deg - theta_td.
  EXPECT_NEAR(r.extras[models::SlipModel::kThetaTo], M_PI - 112 * kDeg, 1e-7);
  EXPECT_NEAR(r.extras[models::SlipModel::kToYdot], -r.extras[models::SlipModel::kTdYdot], 1e-7);
}

TEST(SlipFixedPoint, NeutralEigenvalueRemovedByDeflation) {
  models::SlipModel m = Model(20, 112);
  Vec s0(2);
  s0 << 1.2, 4.0;
  NewtonOptions opt;
  FixedPointResult fp = FindFixedPoint(m, s0, m.NominalInput(), m.DefaultPinned(), opt);
  ASSERT_TRUE(fp.status.ok());
  JacobianResult j = MapJacobian(m, fp.s, m.NominalInput(), opt.fd_step);
  ASSERT_TRUE(j.status.ok());
  Spectrum sp = ComputeSpectrum(j.A, m.NeutralLeftVectors(fp.s, m.NominalInput()));
  ASSERT_EQ(sp.all.size(), 2);
  ASSERT_EQ(sp.effective.size(), 1);
  // Energy conservation: one eigenvalue is 1 ...
  const double d0 = std::abs(sp.all[0] - 1.0), d1 = std::abs(sp.all[1] - 1.0);
  EXPECT_LT(std::min(d0, d1), 1e-6);
  // ... so the other equals det(J) (product of the eigenvalues), an independent check of the
  // deflated value.
  EXPECT_NEAR(sp.effective[0].real(), j.A.determinant(), 1e-6);
  EXPECT_NEAR(sp.lambda_max, std::abs(j.A.determinant()), 1e-6);
  // The energy gradient is a left eigenvector: w^T J = w^T.
  Vec w = m.NeutralLeftVectors(fp.s, m.NominalInput())[0];
  EXPECT_LT((j.A.transpose() * w - w).norm() / w.norm(), 1e-6);
}

TEST(SlipFixedPoint, JacobianAgreesAcrossFiniteDifferenceSteps) {
  models::SlipModel m = Model(20, 110);
  Vec s(2);
  s << 1.2, 2.0;
  JacobianResult a = MapJacobianFd(m, s, m.NominalInput(), 1e-5, true);
  JacobianResult b = MapJacobianFd(m, s, m.NominalInput(), 1e-4, true);
  ASSERT_TRUE(a.status.ok() && b.status.ok());
  // Central differences: error O(h^2) -> steps 1e-5 and 1e-4 agree to ~1e-7 relative.
  EXPECT_LT((a.A - b.A).cwiseAbs().maxCoeff(), 1e-6 * (1 + a.A.cwiseAbs().maxCoeff()));
  EXPECT_LT((a.B - b.B).cwiseAbs().maxCoeff(), 1e-6 * (1 + a.B.cwiseAbs().maxCoeff()));
}

TEST(Spectrum, DeflationOnAKnownMatrix) {
  // J with left eigenvector w = (1, 1, 0) for eigenvalue 1 and the other eigenvalues 0.5 and
  // -0.2 (built as J = V D V^-1).
  Eigen::Matrix3d V;
  V << 1, 1, 0, -1, 0, 1, 0.5, 1, 1;
  Eigen::Matrix3d D = Eigen::Vector3d(1.0, 0.5, -0.2).asDiagonal();
  Mat J = V * D * V.inverse();
  Vec w = V.inverse().transpose().col(0);  // left eigenvector of eigenvalue 1
  Spectrum sp = ComputeSpectrum(J, {w});
  ASSERT_EQ(sp.effective.size(), 2);
  EXPECT_NEAR(sp.effective[0].real(), 0.5, 1e-12);
  EXPECT_NEAR(sp.effective[1].real(), -0.2, 1e-12);
  EXPECT_NEAR(sp.lambda_max, 0.5, 1e-12);
  EXPECT_NEAR(sp.all[0].real(), 1.0, 1e-12);
}

}  // namespace
}  // namespace hopstab::poincare
