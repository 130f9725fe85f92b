// Event-based control of the VPP angle (Sharbafi et al., sec. II-D-2, eqs. 3-13): the apex
// map linearised in the state and in gamma, its controllability, dead-beat pole placement and
// the discrete LQR of eqs. 11-12, and the controller gamma_k = -K X_k applied at each apex,
// with or without the final-fixed-point estimate of eq. 13.
//
// Reduced coordinates (eq. 8): X = [dphi, dxdot, dphidot] = S[1..3] - S*[1..3]; the height
// row and column of the 4x4 Jacobian are the neutral block of eq. 7 and are dropped.
//
// DLQR (eqs. 10-12) has no control weight (R = 0). It is well posed when B^T P B > 0, which
// holds for Q = W^T W > 0 and B != 0 (P >= Q). `r` adds R = r to B^T P B in eqs. 11-12 as an
// optional regularisation (default 0 = the paper's form).
#pragma once

#include <Eigen/Core>
#include <limits>

#include "common/params.hpp"
#include "common/status.hpp"
#include "control/controller.hpp"
#include "poincare/options.hpp"

namespace hopstab::control {

using models::Mat;

struct Controllability {
  int rank = 0;            // numerical rank of [B, AB, ..., A^{n-1} B]
  double sigma_min = 0.0;  // smallest singular value of the controllability matrix
  double sigma_max = 0.0;
  bool controllable = false;  // rank == n
};
// Rank by singular values above rank_tol * sigma_max.
Controllability CheckControllability(const Mat& A, const Mat& B, double rank_tol);

// Single-input dead-beat gain by Ackermann's formula: K = e_n^T C^{-1} A^n, so that the
// characteristic polynomial of A - B K is z^n (all eigenvalues at 0, A - B K nilpotent).
// kNotControllable when C is singular (rank by rank_tol).
Status DeadBeatGain(const Mat& A, const Mat& B, double rank_tol, Mat* K);

struct DlqrOptions {
  double r = 0.0;         // control weight R added to B^T P B (0 = eqs. 11-12 as printed)
  double tol = 1e-12;     // stop when max|P_{k+1} - P_k| <= tol * max(1, max|P_k|)
  int max_iter = 100000;  // Riccati iterations
};
struct DlqrResult {
  Status status;
  Mat K;                  // (m x n), gamma = -K X
  Mat P;                  // solution of eq. 12
  double residual = 0.0;  // max|rhs(P) - P| of eq. 12 at the returned P
};
// Iterates eq. 12 from P = Q to convergence, then K by eq. 11.
DlqrResult Dlqr(const Mat& A, const Mat& B, const Mat& Q, const DlqrOptions& opt);
// Right-hand side of eq. 12 (with R = r): Q + A^T (P - P B (r + B^T P B)^{-1} B^T P) A.
Mat RiccatiRhs(const Mat& A, const Mat& B, const Mat& Q, const Mat& P, double r);

// --- The VPP controller -------------------------------------------------------------------

struct VppDesign {
  enum Method { kDeadBeat = 0, kLqr = 1 };
  int method = kDeadBeat;
  double w_phi = 8.0, w_xdot = 0.5, w_phidot = 0.5;  // W = diag(...) (sec. III-B-2)
  DlqrOptions lqr;
  // Eq. 13: linearise around S_f* = [y_f, pi/2, 0, 0] with y_f estimated from the apex state
  // after the perturbation, instead of around the nominal S*.
  bool estimate_final = false;
  double rank_tol = 1e-10;  // controllability rank threshold (relative singular value)
  // |gamma| is clipped to this [rad]; 0 = no limit (the paper states none).
  double gamma_max = 0.0;
  poincare::NewtonOptions newton;  // fixed point and finite-difference step of the linearisation

  static const ParamTable& Table();  // [analysis] keys (controller, estimate_final, ...)
  static VppDesign FromParams(const ParamSet& p);
};

// The linearised map at a symmetric TSLIP fixed point S = [y, pi/2, 0, 0] with gamma = 0.
struct VppLinearisation {
  Status status;
  models::Vec s_ref;  // the fixed point (4)
  Mat A4, B4;         // full Jacobians dF/dS (4x4) and dF/dgamma (4x1)
  Mat A, B;           // reduced blocks of eq. 7 (3x3, 3x1)
};
// `m` must be a TslipModel (ConfigError otherwise): the reduced form and eq. 13 are TSLIP's.
VppLinearisation LineariseVpp(const models::Model& m, double y_ref,
                              const poincare::NewtonOptions& opt);
// Eq. 13: y_f = y0 + (xdot0^2 + J phidot0^2 / m) / (2 g).
double FinalHeightEstimate(const models::Model& m, const models::Vec& s0);
// The gain of a design for a linearisation (dead-beat or DLQR).
Status DesignGain(const VppDesign& d, const Mat& A, const Mat& B, Mat* K);

// gamma_k = -K X_k (eq. 9), K designed once per trajectory at its first apex (around the
// nominal S* or, with estimate_final, around S_f* of eq. 13).
class VppController : public Controller {
 public:
  VppController(const VppDesign& d, double y_nominal) : d_(d), y_nominal_(y_nominal) {}
  Status Decide(const models::Model& m, const models::Vec& s, ControllerState& st, models::Vec* u,
                DecisionInfo* info) const override;

 private:
  VppDesign d_;
  double y_nominal_;
};

}  // namespace hopstab::control
