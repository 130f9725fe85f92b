// Optimal periodic hops of the moving-mass hopper: the paper's eq. (8), min int u^2 dt over one
// apex-to-apex hop, subject to the pinned dynamics of each domain (C1), continuity across the
// resets (C2) and force / range-of-motion limits (C3). Ambrose & Ames sec. III-A (GPOPS-II
// there; IPOPT here).
//
// Transcription: a fixed domain sequence, one phase per domain visit, starting at the apex
//   double spring: D1 (descent) -> D3 -> D4 -> D1 (ascent)   (the paper's optimal cycle)
//   single spring: D2 (descent) -> D3 -> D2 (ascent)         (mover never on its stop)
// Each phase is Hermite-Simpson collocation (separated form) on n uniform segments with its
// duration T_p as a decision variable: 2n+1 points (nodes and midpoints), each with the
// state x = [q; q'] (6) and the scaled force w = u / u_scale. Within a domain the dynamics are
// linear, x' = A x + b u + c (models/moving_mass.hpp), so the defects are bilinear in (T, x, u)
// and their Jacobian and Hessian are exact and cheap.
// Constraints: defects; at each phase end the guard of the next transition (foot height = 0,
// y = 0, ground force N = 0); x_start(p+1) = Delta_{p+1} x_end(p) (eq. 7); periodicity
// x_start(0) = x_end(last); apex zb' = 0 and foot clearance = H_f at the start; on interior
// points N >= 0 on the ground, stop force >= 0 in D4, foot height >= 0 in flight,
// 0 <= y <= y_max where the mover is free, delta <= delta_solid on the ground, |u| <= u_max
// where the mover is free, u = 0 where it is on its stop (the force is internal there).
// u is continuous across phase boundaries other than touch-down (the played-back force is a
// continuous function of the time since touch-down).
// Cost: Simpson quadrature of u^2 (exactly the collocation's own quadrature).
#pragma once

#include <memory>
#include <vector>

#include "common/param_binder.hpp"
#include "common/params.hpp"
#include "common/status.hpp"
#include "packages/moving_mass/moving_mass.hpp"

namespace hopstab::control {

struct TrajOptOptions {
  int n_flight = 30;  // Hermite-Simpson segments per flight phase
  int n_stance = 20;  // per ground phase
  // IPOPT: converged when the scaled NLP error is below tol (its `tol`), at most max_iter.
  double tol = 1e-9;
  int max_iter = 3000;
  double u_scale = 100.0;  // force scaling of the decision variables [N]
  // Phase duration bounds [s]. The D4 phase of the double spring collapses at the optimum (the
  // mover reaches its stop as the foot lifts off), so the lower bound is near zero.
  double t_phase_min = 1e-5, t_phase_max = 2.0;
  int exact_hessian = 1;  // 0: IPOPT's limited-memory quasi-Newton
  int print_level = 0;    // IPOPT print_level
  // Margin kept from the ends of the mover's stroke (from y = 0 only where the cycle never
  // puts the mover on its stop), so that played-back hops near the optimum do not run into
  // the end stops [m].
  double y_margin = 0.002;
  // Margin kept from the lower spring's solid length [m] (same reason).
  double delta_margin = 0.001;
  // Guess for the single spring's mover position (fraction of y_max) when cold-starting.
  double y_guess_frac = 0.5;

  // The [analysis] keys, each bound to its member (the default is the member's initializer).
  static const ParamSpecBinder<TrajOptOptions>& Spec();
  static const ParamTable& Table();
  static TrajOptOptions FromParams(const ParamSet& p);
};

struct HopPhase {
  int domain = 0;
  int n = 0;                                // segments
  double T = 0.0;                           // duration [s]
  std::vector<models::MovingMass::Vec6> x;  // 2n+1 points
  std::vector<double> u;                    // [N], 2n+1 points
};

struct OptimalHop {
  Status status;
  double h_f = 0.0;
  std::vector<HopPhase> phases;
  double cost = 0.0;  // int u^2 dt [N^2 s]
  int iterations = 0;
  double max_violation = 0.0;  // largest constraint violation at the end
};

// Domain sequence of the variant (see above).
std::vector<int> HopDomains(const models::MovingMassParams& p);

// The NLP, independent of IPOPT (so tests can check derivatives against finite differences).
class HopTranscription {
 public:
  HopTranscription(const models::MovingMass& mm, double h_f, const TrajOptOptions& opt);
  int NumVars() const { return n_vars_; }
  int NumCons() const { return n_cons_; }
  int NnzJac() const { return int(jac_rows_.size()); }
  int NnzHess() const { return int(hess_rows_.size()); }
  void Bounds(double* x_l, double* x_u, double* g_l, double* g_u) const;
  double Objective(const double* v) const;
  void Gradient(const double* v, double* grad) const;
  void Constraints(const double* v, double* g) const;
  const std::vector<int>& JacRows() const { return jac_rows_; }
  const std::vector<int>& JacCols() const { return jac_cols_; }
  void JacobianValues(const double* v, double* vals) const;
  const std::vector<int>& HessRows() const { return hess_rows_; }
  const std::vector<int>& HessCols() const { return hess_cols_; }
  // Lower triangle of sigma * Hess(f) + sum lambda_i Hess(g_i).
  void HessianValues(const double* v, double sigma, const double* lambda, double* vals) const;

  std::vector<double> Pack(const OptimalHop& hop) const;
  OptimalHop Unpack(const double* v) const;
  // Largest violation of bounds and constraints at v.
  double MaxViolation(const double* v) const;

 private:
  struct LinRow {
    std::vector<std::pair<int, double>> coef;
    double c0 = 0.0, lo = 0.0, hi = 0.0;
  };
  int X(int p, int i, int c) const { return off_[p] + 7 * i + c; }
  int W(int p, int i) const { return off_[p] + 7 * i + 6; }
  int T(int p) const { return t_off_ + p; }
  void AddLinear(LinRow r) { lin_.push_back(std::move(r)); }

  const models::MovingMass& mm_;
  double h_f_;
  TrajOptOptions opt_;
  std::vector<int> dom_, n_, off_;
  int t_off_ = 0, n_vars_ = 0, n_defects_ = 0, n_cons_ = 0;
  std::vector<LinRow> lin_;
  std::vector<double> x_l_, x_u_;
  std::vector<int> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
  std::vector<int> hess_t_start_;  // per phase: index of its (T, v) entries in the Hessian
  std::vector<int> hess_w_start_;  // per phase: index of its (w, w) entries
};

// A cold-start guess from the hybrid simulator: the passive hop (double spring) or the hop
// with the mover held by the actuator (single spring), resampled onto the collocation points.
OptimalHop InitialGuess(const models::MovingMassModel& model, double h_f,
                        const TrajOptOptions& opt);

// Solves eq. (8) for clearance h_f, from `warm` (a previous solution with the same phase
// layout) or a cold guess. status: kOk, or kOptimizerFailed with IPOPT's message.
OptimalHop SolveOptimalHop(const models::MovingMassModel& model, double h_f,
                           const TrajOptOptions& opt, const OptimalHop* warm = nullptr);

// Quantities of Table I from a hop (Simpson quadrature on the collocation points).
struct HopMetrics {
  double f_max = 0.0;           // max |u| [N]
  double e_mech = 0.0;          // int |u y'| dt (eq. 9) [J]
  double e_elec = 0.0;          // int |u y' + u^2 / K_m^2| dt (eq. 10) [J]
  double act_work = 0.0;        // int u y' dt [J]
  double cost = 0.0;            // int u^2 dt [N^2 s]
  double hop_time = 0.0;        // [s]
  double actuation_time = 0.0;  // total duration of the phases where the mover is free [s]
};
HopMetrics Evaluate(const models::MovingMass& mm, const OptimalHop& hop);

// The force table to play back, time from touch-down (phases reordered so the descent is last).
models::Playback MakePlayback(const OptimalHop& hop);
// Section state at the hop's apex (start of the first phase).
models::Vec ApexSection(const OptimalHop& hop);

}  // namespace hopstab::control
