// Dead-beat and DLQR gains for the VPP angle (Sharbafi et al., eqs. 7-12).
#include "control/vpp_gains.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "packages/tslip/tslip.hpp"

namespace hopstab {
namespace {
using control::Mat;
constexpr double kPi = 3.14159265358979323846;

control::VppLinearisation TslipLin(double k_tilde, double mu, double r_vpp) {
  models::TslipParams p;
  p.k = k_tilde * p.mass * p.g / p.l0;
  p.mu = mu;
  p.r_vpp = r_vpp;
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = 1e-11;
  models::TslipModel m(p, o);
  return control::LineariseVpp(m, 1.125, poincare::NewtonOptions{});
}

Mat Example(Mat* B) {
  Mat A(3, 3);
  A << 0.9, 0.2, -0.1, -0.3, 0.5, 0.4, 0.1, -0.7, 0.8;
  *B = Mat(3, 1);
  *B << 0.5, -1.0, 2.0;
  return A;
}

TEST(VppGains, DeadBeatClosedLoopIsNilpotent) {
  Mat B;
  Mat A = Example(&B);
  Mat K;
  ASSERT_TRUE(control::DeadBeatGain(A, B, 1e-10, &K).ok());
  Mat M = A - B * K;
  EXPECT_LT((M * M * M).cwiseAbs().maxCoeff(), 1e-8);
  // The TSLIP linearisation of sec. III-B: [k~, mu, r_VPP] = [20, 0.5, 0.01].
  control::VppLinearisation L = TslipLin(20, 0.5, 0.01);
  ASSERT_TRUE(L.status.ok());
  EXPECT_TRUE(control::CheckControllability(L.A, L.B, 1e-10).controllable);
  ASSERT_TRUE(control::DeadBeatGain(L.A, L.B, 1e-10, &K).ok());
  M = L.A - L.B * K;
  EXPECT_LT((M * M * M).cwiseAbs().maxCoeff(), 1e-8 * std::max(1.0, K.cwiseAbs().maxCoeff()));
}

TEST(VppGains, UncontrollablePairIsRejected) {
  Mat A = Mat::Identity(3, 3);
  A(2, 2) = 0.5;
  Mat B(3, 1);
  B << 1, 1, 0;  // the third mode is unreachable, and the first two are identical
  EXPECT_FALSE(control::CheckControllability(A, B, 1e-10).controllable);
  Mat K;
  EXPECT_EQ(control::DeadBeatGain(A, B, 1e-10, &K).code, Outcome::kNotControllable);
}

// Eq. 12 by substitution, eq. 11 by its formula, and optimality checked by simulation: the
// closed-loop cost sum_{n>=0} X_n^T Q X_n equals X_0^T P X_0 and any other gain costs more.
TEST(VppGains, DlqrSolvesTheRiccatiEquationAndIsOptimal) {
  for (int c = 0; c < 2; ++c) {
    Mat A, B;
    if (c == 0) {
      A = Example(&B);
    } else {
      control::VppLinearisation L = TslipLin(20, 0.5, 0.01);
      ASSERT_TRUE(L.status.ok());
      A = L.A;
      B = L.B;
    }
    Eigen::Vector3d w(8, 0.5, 0.5);
    const Mat W = w.asDiagonal();
    const Mat Q = W.transpose() * W;
    control::DlqrResult r = control::Dlqr(A, B, Q, control::DlqrOptions{});
    ASSERT_TRUE(r.status.ok()) << r.status.message;
    const Mat& P = r.P;
    // Single input: B^T P B is a scalar.
    const double btpb = (B.transpose() * P * B)(0, 0);
    const Mat rhs = Q + A.transpose() * (P - (P * B) * (B.transpose() * P) / btpb) * A;
    EXPECT_LT((rhs - P).cwiseAbs().maxCoeff(), 1e-9 * P.cwiseAbs().maxCoeff());
    const Mat K = (B.transpose() * P * A) / btpb;
    EXPECT_LT((K - r.K).cwiseAbs().maxCoeff(), 1e-9 * K.cwiseAbs().maxCoeff());
    Eigen::SelfAdjointEigenSolver<Mat> es(P);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
    auto cost = [&](const Mat& G, const Eigen::Vector3d& x0) {
      Eigen::Vector3d x = x0;
      double j = 0;
      for (int n = 0; n < 2000; ++n) {
        j += x.dot(Q * x);
        x = (A - B * G) * x;
      }
      return j;
    };
    const Eigen::Vector3d x0(0.3, -0.2, 0.5);
    EXPECT_NEAR(cost(r.K, x0), x0.dot(P * x0), 1e-7 * x0.dot(P * x0));
    for (int i = 0; i < 3; ++i)
      for (double e : {-1e-3, 1e-3}) {
        Mat G = r.K;
        G(0, i) += e * std::max(1.0, std::fabs(G(0, i)));
        EXPECT_GT(cost(G, x0), cost(r.K, x0));
      }
  }
}

TEST(VppGains, ControllerClipsGammaToGammaMax) {
  models::TslipParams p;
  p.k = 20 * p.mass * p.g;
  p.r_vpp = 0.01;
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = 1e-10;
  models::TslipModel m(p, o);
  control::VppDesign d;
  d.gamma_max = 0.5;
  control::VppController c(d, 1.125);
  control::ControllerState st;
  models::Vec s(4), u;
  s << 1.125, 0.0, 0.0, 0.0;  // trunk horizontal: the unclipped dead-beat gamma is several rad
  ASSERT_TRUE(c.Decide(m, s, st, &u, nullptr).ok());
  EXPECT_EQ(std::fabs(u[0]), 0.5);
  const double k_phi = st.memory[4];
  EXPECT_GT(std::fabs(k_phi * kPi / 2), 0.5);
}

TEST(VppGains, FinalHeightEstimateIsTheApexEnergyBalance) {
  models::TslipParams p;
  p.k = 20 * p.mass * p.g;
  models::TslipModel m(p, {});
  models::Vec s(4);
  s << 1.125, 70 * kPi / 180, 1.0, 0.4;
  // m g y_f = m g y0 + m xdot^2 / 2 + J phidot^2 / 2
  const double e = p.mass * p.g * 1.125 + 0.5 * p.mass * 1.0 + 0.5 * p.inertia * 0.16;
  EXPECT_NEAR(control::FinalHeightEstimate(m, s), e / (p.mass * p.g), 1e-14);
}

}  // namespace
}  // namespace hopstab
