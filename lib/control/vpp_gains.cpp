#include "control/vpp_gains.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/errors.hpp"
#include "poincare/fixed_point.hpp"
#include "poincare/return_map.hpp"

namespace hopstab::control {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

Mat ControllabilityMatrix(const Mat& A, const Mat& B) {
  const int n = int(A.rows()), m = int(B.cols());
  Mat C(n, n * m);
  Mat blk = B;
  for (int i = 0; i < n; ++i) {
    C.middleCols(i * m, m) = blk;
    blk = A * blk;
  }
  return C;
}
}  // namespace

Controllability CheckControllability(const Mat& A, const Mat& B, double rank_tol) {
  Controllability c;
  const Mat C = ControllabilityMatrix(A, B);
  Eigen::JacobiSVD<Mat> svd(C);
  const auto& sv = svd.singularValues();
  c.sigma_max = sv.size() ? sv[0] : 0.0;
  c.sigma_min = sv.size() ? sv[sv.size() - 1] : 0.0;
  for (int i = 0; i < sv.size(); ++i)
    if (sv[i] > rank_tol * c.sigma_max) ++c.rank;
  c.controllable = c.rank == A.rows();
  return c;
}

Status DeadBeatGain(const Mat& A, const Mat& B, double rank_tol, Mat* K) {
  const int n = int(A.rows());
  if (B.cols() != 1) return Status::Fail(Outcome::kInvalidPoint, "dead-beat: single input only");
  const Controllability c = CheckControllability(A, B, rank_tol);
  if (!c.controllable) return Status::Fail(Outcome::kNotControllable, "(A, B) not controllable");
  const Mat C = ControllabilityMatrix(A, B);
  Mat An = Mat::Identity(n, n);
  for (int i = 0; i < n; ++i) An = An * A;
  // Ackermann: K = e_n^T C^{-1} A^n (desired characteristic polynomial z^n).
  Mat en = Mat::Zero(1, n);
  en(0, n - 1) = 1.0;
  *K = en * Eigen::FullPivLU<Mat>(C).solve(An);
  return Status::Ok();
}

Mat RiccatiRhs(const Mat& A, const Mat& B, const Mat& Q, const Mat& P, double r) {
  const Mat BtP = B.transpose() * P;
  Mat S = BtP * B;
  S.diagonal().array() += r;
  const Mat inner = P - BtP.transpose() * Eigen::FullPivLU<Mat>(S).solve(BtP);
  return Q + A.transpose() * inner * A;
}

DlqrResult Dlqr(const Mat& A, const Mat& B, const Mat& Q, const DlqrOptions& opt) {
  DlqrResult res;
  Mat P = Q;
  int it = 0;
  for (; it < opt.max_iter; ++it) {
    Mat Pn = RiccatiRhs(A, B, Q, P, opt.r);
    Pn = 0.5 * (Pn + Pn.transpose());
    if (!Pn.allFinite()) {
      res.status = Status::Fail(Outcome::kNonFinite, "Riccati iteration diverged");
      return res;
    }
    const double d = (Pn - P).cwiseAbs().maxCoeff();
    P = Pn;
    if (d <= opt.tol * std::max(1.0, P.cwiseAbs().maxCoeff())) break;
  }
  res.P = P;
  res.residual = (RiccatiRhs(A, B, Q, P, opt.r) - P).cwiseAbs().maxCoeff();
  if (it == opt.max_iter) {
    res.status = Status::Fail(Outcome::kNoConvergence, "Riccati iteration did not converge");
    res.status.iterations = it;
    return res;
  }
  Mat S = B.transpose() * P * B;
  S.diagonal().array() += opt.r;
  Eigen::FullPivLU<Mat> lu(S);
  if (!lu.isInvertible()) {
    res.status = Status::Fail(Outcome::kSingular, "B^T P B singular");
    return res;
  }
  res.K = lu.solve(B.transpose() * P * A);  // eq. 11
  res.status = Status::Ok();
  res.status.iterations = it;
  res.status.residual = res.residual;
  return res;
}

const ParamTable& VppDesign::Table() {
  static const VppDesign d;
  static const ParamTable t = {
      {"w_phi", "1", d.w_phi, 0, kInf, false, false, "LQR weight W on the trunk angle"},
      {"w_xdot", "1", d.w_xdot, 0, kInf, false, false, "LQR weight W on the forward speed"},
      {"w_phidot", "1", d.w_phidot, 0, kInf, false, false,
       "LQR weight W on the trunk angular velocity"},
      {"lqr_r", "1", d.lqr.r, 0, kInf, true, false,
       "control weight R added to B^T P B (0 = eqs. 11-12 as printed)"},
      {"lqr_tol", "1", d.lqr.tol, 0, kInf, false, false, "Riccati iteration tolerance"},
      {"lqr_max_iter",
       "1",
       double(d.lqr.max_iter),
       1,
       1e9,
       true,
       true,
       "Riccati iterations",
       {},
       true},
      {"estimate_final",
       "1",
       0.0,
       0,
       1,
       true,
       true,
       "linearise around the eq. 13 final fixed point (1) or the nominal one (0)",
       {},
       true},
      {"rank_tol", "1", d.rank_tol, 0, 1, false, false,
       "relative singular value below which the controllability matrix loses rank"},
      {"gamma_max", "rad", d.gamma_max, 0, kInf, true, false,
       "|gamma| is clipped to this; 0 = no limit (the paper states none)"},
  };
  return t;
}

VppDesign VppDesign::FromParams(const ParamSet& p) {
  VppDesign d;
  d.w_phi = p.Get("w_phi");
  d.w_xdot = p.Get("w_xdot");
  d.w_phidot = p.Get("w_phidot");
  d.lqr.r = p.Get("lqr_r");
  d.lqr.tol = p.Get("lqr_tol");
  d.lqr.max_iter = int(p.Get("lqr_max_iter"));
  d.estimate_final = p.Get("estimate_final") != 0.0;
  d.rank_tol = p.Get("rank_tol");
  d.gamma_max = p.Get("gamma_max");
  d.newton = poincare::NewtonOptions::FromParams(p);
  return d;
}

VppLinearisation LineariseVpp(const models::Model& m, double y_ref,
                              const poincare::NewtonOptions& opt) {
  VppLinearisation L;
  const models::VppPosture* vpp = m.AsVppPosture();
  if (!vpp)
    throw ConfigError("", "model.name",
                      "VPP control needs the vpp_posture capability, model " + m.Name() +
                          " has none");
  const models::Vec s = vpp->UprightApex(y_ref);
  const models::Vec u = models::Vec::Zero(1);  // gamma* = 0 (sec. II-D-2)
  poincare::FixedPointResult fp = poincare::FindFixedPoint(m, s, u, m.DefaultPinned(), opt);
  if (!fp.status.ok()) {
    L.status = fp.status;
    return L;
  }
  L.s_ref = fp.s;
  poincare::JacobianResult jr = poincare::MapJacobian(m, fp.s, u, opt.fd_step, true);
  if (!jr.status.ok()) {
    L.status = jr.status;
    return L;
  }
  L.A4 = jr.A;
  L.B4 = jr.B;
  // Eq. 7: the posture block (all but the neutral height).
  const std::vector<int> x = vpp->PostureComponents();
  const auto n = Eigen::Index(x.size());
  L.A.resize(n, n);
  L.B.resize(n, jr.B.cols());
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) L.A(i, j) = jr.A(x[size_t(i)], x[size_t(j)]);
    L.B.row(i) = jr.B.row(x[size_t(i)]);
  }
  L.status = Status::Ok();
  return L;
}

double FinalHeightEstimate(const models::Model& m, const models::Vec& s0) {
  const models::VppPosture* vpp = m.AsVppPosture();
  if (!vpp)
    throw ConfigError("", "model.name",
                      "eq. 13 needs the vpp_posture capability, model " + m.Name() + " has none");
  return vpp->FinalHeightEstimate(s0);
}

Status DesignGain(const VppDesign& d, const Mat& A, const Mat& B, Mat* K) {
  if (d.method == VppDesign::kDeadBeat) return DeadBeatGain(A, B, d.rank_tol, K);
  const Controllability c = CheckControllability(A, B, d.rank_tol);
  if (!c.controllable) return Status::Fail(Outcome::kNotControllable, "(A, B) not controllable");
  Eigen::Vector3d w(d.w_phi, d.w_xdot, d.w_phidot);
  const Mat W = w.asDiagonal();
  DlqrResult r = Dlqr(A, B, W.transpose() * W, d.lqr);
  if (!r.status.ok()) return r.status;
  *K = r.K;
  return Status::Ok();
}

Status VppController::Decide(const models::Model& m, const models::Vec& s, ControllerState& st,
                             models::Vec* u, DecisionInfo* info) const {
  if (st.memory.size() == 0) {
    // Design at the first apex: around S* or around the eq. 13 estimate S_f*.
    const double y_ref = d_.estimate_final ? FinalHeightEstimate(m, s) : y_nominal_;
    VppLinearisation L = LineariseVpp(m, y_ref, d_.newton);
    if (!L.status.ok()) return L.status;
    Mat K;
    Status gs = DesignGain(d_, L.A, L.B, &K);
    if (!gs.ok()) return gs;
    st.memory.resize(7);
    st.memory.head(4) = L.s_ref;
    for (int i = 0; i < 3; ++i) st.memory[4 + i] = K(0, i);
  }
  double gamma = 0.0;
  for (int i = 0; i < 3; ++i) gamma -= st.memory[4 + i] * (s[1 + i] - st.memory[1 + i]);
  if (d_.gamma_max > 0.0) gamma = std::clamp(gamma, -d_.gamma_max, d_.gamma_max);
  *u = models::Vec::Constant(1, gamma);
  if (info) *info = DecisionInfo{};
  return Status::Ok();
}

}  // namespace hopstab::control
