// 1-D moving-mass hopper with a series (lower) spring and, optionally, a parallel (upper)
// spring. Ambrose & Ames, "Improved Performance on Moving-Mass Hopping Robots with Parallel
// Elasticity", sec. II, eqs. (1)-(7).
//
// Coordinates q = (z_b, y, delta) [m]: body height, deflection of the upper (parallel) spring,
// deflection of the lower (series) spring. The mass matrix of eq. (1) is the one of
//   T = 1/2 M_b zb'^2 + 1/2 M_m (zb' - y')^2 + 1/2 M_f (zb' + delta')^2,
// so the mover sits at z_b - y (y > 0: mover below its stop, upper spring compressed) and the
// foot at z_b + delta - l_b (delta > 0 compresses the lower spring). Foot height
// h_foot = z_b + delta - l_b (`l_b` only fixes the origin of z_b). u > 0 pushes the mover down
// and the body up (B = [0 1 0]^T). H = K q + C q' + G with K = diag(0, k_p, k_s),
// C = diag(c_b, c_p, c_s), G = g [M_0, -M_m, M_f] (eq. 1; c_b acts on the body alone).
//
// Engine state (kDim = 10): [z_b, y, delta, zb', y', delta', tau, W_u, W_d, E_abs]:
//   tau   playback clock [s], reset to 0 at every touch-down (open-loop playback with time
//         reset, sec. III-B);
//   W_u   actuator work int u y' dt [J]; W_d viscous loss int (c_b zb'^2 + c_p y'^2 +
//         c_s delta'^2) dt [J]; E_abs int |u y'| dt [J] (eq. 9). Impact losses are the rest.
//
// Domains (PARAMETERS.md reading of Fig. 3), with the holonomic constraints of eq. (5):
//   D1 = 0: flight, mover on its stop   J1 = [0 1 0]
//   D2 = 1: flight, mover free           (none)
//   D3 = 2: ground, mover free           J3 = [1 0 1]
//   D4 = 3: ground, mover on its stop    J4 = [0 1 0; 1 0 1]
// Pinned dynamics (eqs. 3, 4 with J' = 0, the Jacobians are constant): M q'' + H = B u + J^T F,
// J q'' = 0, F from eq. (6). F[ground] is the normal force N on the foot (generalised force on
// z_b and delta, i.e. on the foot height); F[stop] is the force of the stop on the y coordinate
// (> 0 pushes the mover down, away from the stop: the stop can only push that way).
// Resets (eq. 7) read as Delta = I - M^-1 J^T (J M^-1 J^T)^-1 J with the next domain's J
// (perfectly plastic). Positions do not jump.
//
// Guards (all as engine guard functions, constraint forces included):
//   flight:   touch-down, foot height falling through 0 -> D3 (D1 and D2; D4 when the mover is
//             locked); apex, zb' falling through 0 -> section reached;
//             D2 only: mover reaches its stop (y falling through 0) -> D1 (plastic, J1);
//             D1 only with flight_latch = 0: stop force falling through 0 -> D2;
//   ground:   lift-off, N falling through 0 -> D2 (from D3) / D1 (from D4);
//             D3 only: mover reaches its stop (y falling through 0) -> D4 (plastic, J4);
//             D4 only (mover not locked): stop force falling through 0 -> D3;
//   limits:   y rising through y_max -> kActuatorLimit (stroke), delta rising through
//             delta_solid -> kBottomedOut (lower spring solid).
//   At touch-down from D1 the stop releases at once (D1 -> D3, the paper's diagonal arrow)
//   unless the force then would pull the mover onto the stop (y'' < 0 in D3): then D4.
// Reading choices (also in docs/reproduction/moving_mass.md):
//  - "compression-only lower spring" = the ground can only push (N >= 0, lift-off at N = 0);
//    the spring itself is linear and carries the foot in flight (its top is clamped);
//  - flight_latch = 1 (default): in flight the stop holds the mover both ways (the paper's D1
//    with its bilateral J1 and "no input until touch-down"; descending, the stop would have to
//    pull with at most M_m c_b |zb'| / M_0 ~ 3 N, the "lock" current of sec. IV-A);
//  - mover_locked = 1: the mover is held to the body all hop (D1 <-> D4); the single-spring
//    robot at zero force, whose mover rests on an end stop, used for its passive loss.
//
// Section (Poincare map at apex, zb' = 0): s = [z_b, y, y', delta, delta']. In the double-spring
// cycle the mover is on its stop at apex: y, y' are then ignored (taken as 0) and returned as 0
// (eigenvalues 0). Without the latch (flight_latch = 0) the hop starts in D2 (the stop force is
// zero at apex and would turn into a pull). Input: none; u(t) is the played-back force table
// (Playback) plus an optional PD on y about the table's reference (pd_kp, pd_kd; sec. III-B),
// clipped to |u| <= u_max. Without a table u = 0 (the passive hop).
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <vector>

#include "hybrid/engine.hpp"
#include "models/model.hpp"
#include "models/spec.hpp"

namespace hopstab::models {

struct MovingMassParams {
  double m_b = 2.0, m_m = 2.5, m_f = 0.15;  // body, mover, foot [kg]
  double k_p = 16000.0, k_s = 14000.0;      // parallel (upper), series (lower) stiffness [N/m]
  double c_b = 2.0, c_p = 15.0, c_s = 8.0;  // body, parallel, series damping [N s/m]
  double g = 9.81;                          // [m/s^2]
  double l_b = 0.3;                         // body height above the foot at rest spring lengths [m]
  double y_max = 0.08;                      // mover stroke: 0 <= y <= y_max [m]
  // Lower spring solid at this deflection [m]. None by default: the paper names the solid
  // length as what limited its hardware's hop height, not its Table I optimisation, which runs
  // smoothly to 0.5 m (shared/PARAMETERS.md; a 0.05 m limit binds from 0.3 m on, issue 14).
  double delta_solid = std::numeric_limits<double>::infinity();
  double u_max = 450.0;             // peak actuator force [N]
  double u_cont = 75.0;             // continuous force rating [N] (reported, not enforced)
  double k_m = 15.1;                // motor constant [N / sqrt(W)]: P_elec = u y' + u^2 / k_m^2
  int springs = 2;                  // 1: single spring (series only), 2: double (series + parallel)
  double pd_kp = 0.0, pd_kd = 0.0;  // PD on y about the playback reference [N/m, N s/m]
  bool flight_latch = true;
  bool mover_locked = false;

  // The declarative spec: the defaults above are the job table's defaults. springs = 1 takes
  // k_p = 0 and c_p = c_p_single (k_p, c_p are ignored, so one config can serve both variants
  // on a grid over springs).
  static const ParamSpecBinder<MovingMassParams>& Spec();
  static ParamTable Table() { return Spec().Table(); }
  static MovingMassParams FromParams(const ParamSet& p, const std::string& file) {
    return Spec().Make(p, file);
  }
  double m_0() const { return m_b + m_m + m_f; }
};

// Indices and the per-domain linear algebra (shared with the trajectory optimiser).
struct MovingMass {
  static constexpr int kDim = 10;
  using State = std::array<double, kDim>;
  enum Index { kZb = 0, kY, kDelta, kZbd, kYd, kDeltad, kTau, kWu, kWd, kEabs };
  enum Domain { kD1 = 0, kD2 = 1, kD3 = 2, kD4 = 3, kNumDomains = 4 };
  using Mat3 = Eigen::Matrix3d;
  using Vec3 = Eigen::Vector3d;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Row6 = Eigen::Matrix<double, 1, 6>;

  // Pinned dynamics of one domain, linear in (x, u) with x = [q; q'] (6):
  //   x' = A x + b u + c; constraint forces F_i = fx_i x + fu_i u + f0_i.
  struct DomainDyn {
    Mat6 A;
    Vec6 b, c;
    bool has_ground = false, has_stop = false;
    Row6 n_x, s_x;  // ground normal force N and stop force rows
    double n_u = 0, n_0 = 0, s_u = 0, s_0 = 0;
    Mat6 reset;  // velocity reset into this domain (eq. 7), identity on positions
  };

  explicit MovingMass(const MovingMassParams& p);
  const MovingMassParams& params() const { return p_; }
  const DomainDyn& dyn(int d) const { return dyn_[d]; }
  const Mat3& mass() const { return M_; }

  // Mechanical energy T + V of x = [q; q'] [J] (V = 0 at q = 0; foot-height reference l_b).
  double Energy(const Vec6& x) const;
  double FootHeight(const Vec6& x) const { return x[kZb] + x[kDelta] - p_.l_b; }
  double GroundForce(int d, const Vec6& x, double u) const;
  double StopForce(int d, const Vec6& x, double u) const;
  // Unpinned generalised accelerations q'' for domain d (eq. 3 with eq. 6) [m/s^2].
  Vec3 Accel(int d, const Vec6& x, double u) const;

 private:
  MovingMassParams p_;
  Mat3 M_;
  std::array<DomainDyn, kNumDomains> dyn_;
};

// A force trajectory to play back, with time measured from touch-down (sec. III-B), on the
// Hermite-Simpson points of the optimiser: per phase a uniform grid of 2n+1 points over
// [t0, t0 + T]; u and the y reference are interpolated quadratically per segment. Past the end
// the last values are held.
struct Playback {
  struct Phase {
    double t0 = 0.0, T = 0.0;
    int n = 0;  // segments
    std::vector<double> u, y, yd;
  };
  std::vector<Phase> phases;
  double tau_apex = 0.0;  // time of the nominal apex after touch-down [s]
  // u, y_ref, y'_ref at time tau after touch-down.
  void Eval(double tau, double* u, double* y, double* yd) const;
};

// The engine System (hybrid/engine.hpp).
class MovingMassSystem {
 public:
  static constexpr int kDim = MovingMass::kDim;
  using State = MovingMass::State;
  enum Guard {
    kTouchDown = 0,
    kApex,
    kStop,     // mover reaches its stop (D2, D3)
    kRelease,  // stop force reaches zero (D1 without latch, D4)
    kLiftOff,  // N reaches zero (D3, D4)
    kStroke,   // y reaches y_max
    kSolid,    // delta reaches delta_solid
    kNumGuardKinds
  };

  MovingMassSystem(const MovingMass& mm, const Playback* pb) : mm_(mm), pb_(pb) {}
  double Input(const State& x) const;
  void Flow(int domain, double t, const State& x, State& dxdt) const;
  int NumGuards(int domain) const;
  hybrid::GuardDirection Direction(int domain, int guard) const;
  double GuardValue(int domain, int guard, double t, const State& x) const;
  hybrid::Jump OnGuard(int domain, int guard, double t, State& x) const;
  // The guard kind behind a domain's guard index.
  Guard Kind(int domain, int guard) const;

  static MovingMass::Vec6 Q(const State& x) {
    MovingMass::Vec6 v;
    for (int i = 0; i < 6; ++i) v[i] = x[i];
    return v;
  }

 private:
  const MovingMass& mm_;
  const Playback* pb_;
};

class MovingMassModel : public Model {
 public:
  enum StateIndex { kSZb = 0, kSY, kSYd, kSDelta, kSDeltad };
  // Extras (apex -> touch-down, stance and apex -> apex times are MapResult's standard
  // outputs; the model is 1-D, so it has no step length).
  enum Extra {
    kTdVel = 0,      // body velocity at touch-down [m/s]
    kActWork,        // int u y' [J]
    kEMech,          // int |u y'| [J] (eq. 9)
    kViscousLoss,    // [J]
    kImpactLoss,     // energy lost in the plastic impacts [J]
    kFMax,           // max |u| [N]
    kApexClearance,  // foot height at the next apex [m]
    kNumExtras
  };

  MovingMassModel(const MovingMassParams& p, const hybrid::IntegratorOptions& opt,
                  std::shared_ptr<const Playback> pb = nullptr);

  static const ModelInfo& Describe();
  const ModelInfo& Info() const override { return Describe(); }
  Vec NominalInput() const override { return Vec(0); }
  // Trajectory rows: z_b, y, delta, zb', y', delta', u.
  MapResult Map(const Vec& s, const Vec& u, Trajectory* traj = nullptr) const override;

  const MovingMassParams& params() const { return p_; }
  const MovingMass& mm() const { return mm_; }
  const hybrid::IntegratorOptions& integrator() const { return opt_; }
  // The same robot with another force table / PD gains / locked mover.
  std::unique_ptr<MovingMassModel> With(std::shared_ptr<const Playback> pb) const;
  std::unique_ptr<MovingMassModel> WithParams(const MovingMassParams& p) const;
  // Domain the hop starts in at apex.
  int ApexDomain() const;
  // Full engine state at apex for section state s.
  MovingMass::State ApexState(const Vec& s) const;
  // Section state of an engine state at apex.
  Vec Section(const MovingMass::State& x) const;

 private:
  MovingMassParams p_;
  hybrid::IntegratorOptions opt_;
  MovingMass mm_;
  std::shared_ptr<const Playback> pb_;
};

}  // namespace hopstab::models
