#include "packages/sea_leg/contact.hpp"

#include <cmath>

namespace hopstab::sea_leg {

StickSolution SolveStick(const Mat3& M, const Vec3& f, const ContactKinematics& k) {
  return SolveStickInv(M.inverse(), f, k);
}

StickSolution SolveStickInv(const Mat3& Minv, const Vec3& f, const ContactKinematics& k) {
  const Eigen::Matrix2d A = k.W.transpose() * Minv * k.W;
  StickSolution s;
  s.lambda = -A.inverse() * (k.W.transpose() * Minv * f + k.bias);
  s.qdd = Minv * (f + k.W * s.lambda);
  return s;
}

SlipSolution SolveSlip(const Mat3& M, const Vec3& f, const ContactKinematics& k, int s, double mu) {
  return SolveSlipInv(M.inverse(), f, k, s, mu);
}

SlipSolution SolveSlipInv(const Mat3& Minv, const Vec3& f, const ContactKinematics& k, int s,
                          double mu) {
  const Vec3 wn = k.W.col(0);
  const Vec3 v = wn - double(s) * mu * k.W.col(1);
  SlipSolution r;
  r.denom = wn.dot(Minv * v);
  r.lambda_n = -(wn.dot(Minv * f) + k.bias[0]) / r.denom;
  r.qdd = Minv * (f + v * r.lambda_n);
  return r;
}

ImpactSolution SolveImpact(const Mat3& M, const ContactKinematics& k, const Vec3& qd_minus,
                           double mu) {
  const Mat3 Minv = M.inverse();
  const Eigen::Matrix2d A = k.W.transpose() * Minv * k.W;
  ImpactSolution r;
  r.lambda_stick = -A.inverse() * (k.W.transpose() * qd_minus);
  if (std::fabs(r.lambda_stick[1]) <= mu * r.lambda_stick[0]) {
    r.lambda = r.lambda_stick;
    r.qd_plus = qd_minus + Minv * k.W * r.lambda;
    return r;
  }
  // Outside the cone: the foot keeps sliding the way the sticking impulse would have had to
  // stop it against, so friction is at its limit opposite that slip.
  r.sliding = true;
  r.slip_sign = r.lambda_stick[1] > 0 ? -1 : 1;
  const Vec3 wn = k.W.col(0);
  const Vec3 v = wn - double(r.slip_sign) * mu * k.W.col(1);
  const double ln = -wn.dot(qd_minus) / wn.dot(Minv * v);
  r.lambda = Vec2(ln, -double(r.slip_sign) * mu * ln);
  r.qd_plus = qd_minus + Minv * v * ln;
  return r;
}

}  // namespace hopstab::sea_leg
