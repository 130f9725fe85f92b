// Trunk-SLIP (TSLIP) with velocity-based leg adjustment (VBLA) in flight and virtual-pivot-
// point posture control (VPPC) in stance. Sharbafi, Maufroy, Maus, Seyfarth, Nili Ahmadabadi,
// Yazdanpanah: "Controllers for Robust Hopping with Upright Trunk based on the Virtual Pendulum
// Concept", section II (Table I, eqs. 1-2; the apex section of II-B).
//
// Section state s = [y, phi, xdot, phidot]:
//   y      CoM height at apex [m]
//   phi    trunk angle [rad], counter-clockwise from the +x axis (pi/2 = upright)
//   xdot   CoM forward speed at apex [m/s]
//   phidot trunk angular velocity [rad/s]
// Input u = [gamma]: VPP angle for the next stance [rad] (nominal: the `gamma` parameter, 0).
// Stance state (engine): [x, y, phi, xdot, ydot, phidot] with x the CoM position measured from
// the foot (the foot is at the origin during stance).
//
// Geometry and sign conventions (the paper leaves them open; choices made here):
//  - the hip sits r_com below the CoM on the trunk axis: hip = CoM - r_com (cos phi, sin phi);
//  - the leg is a massless prismatic spring from the hip to the foot, F_s = k (l0 - l);
//  - psi (eq. 2) is the angle from the leg axis (unit vector foot -> hip, e_l) to the trunk
//    axis (hip -> CoM, e_t), counter-clockwise positive: cos psi = e_l.e_t, sin psi = e_l x e_t;
//  - the VPP sits r_vpp from the CoM in the direction at angle (phi - gamma) from +x, i.e.
//    gamma is measured clockwise from the trunk axis. With these two readings eq. 2 is exactly
//    the condition that the ground reaction force (GRF) points from the foot to the VPP:
//      GRF = F_s e_l + F_n e_n,  e_n = e_l rotated +90 deg,
//      F_n = F_s (r_com sin psi + r_vpp sin(psi - gamma)) / (l + r_com cos psi + r_vpp cos(psi -
//      gamma)),
//    and tau = F_n l (eq. 2) is the torque the hip applies to the leg (the trunk gets -tau).
//    With a massless leg the trunk moment about the CoM is (foot - CoM) x GRF.
//  - VBLA (eq. 1): the leg points from the hip along O = (1 - mu) V + mu G with
//    V = CoM velocity / sqrt(g l0) and G = (0, -1). Choice of the moment the direction is taken
//    (`vbla_timing`): "continuous" (default) = the massless leg follows O(t) computed from the
//    current CoM velocity during the whole descent, touch-down when the foot (hip + l0 O/|O|)
//    reaches the ground; "apex" = O is frozen at the apex velocity.
//  - lift-off when the leg reaches l0 (guard l - l0 rising). Flight is ballistic and solved in
//    closed form (trunk at constant angular velocity); only the touch-down time is found by a
//    scan + toms748 root search on the foot height, starting at the apex.
//  - the apex is the CoM apex (ydot = 0).
//
// Neutral direction (eq. 7): at the symmetric fixed points S* = [y*, pi/2, 0, 0] with gamma = 0,
// the mirror symmetry (x -> -x, phi -> pi - phi, gamma -> -gamma) makes the Jacobian block
// diagonal, diag(1, A): e_y is a left eigenvector with eigenvalue 1 (the height is neutral,
// the vertical spring-mass hop conserves energy). NeutralLeftVectors returns e_y; the
// effective eigenvalues are then those of the 3x3 block A. Fixed points pin y.
#pragma once

#include <array>
#include <cmath>

#include "hybrid/dual.hpp"
#include "hybrid/engine.hpp"
#include "models/model.hpp"
#include "models/spec.hpp"

namespace hopstab::models {

struct TslipParams {
  double mass = 80.0;     // m [kg] (Table I)
  double inertia = 4.58;  // J [kg m^2] (Table I)
  double r_com = 0.1;     // hip-CoM distance [m] (Table I)
  double l0 = 1.0;        // leg rest length [m] (Table I)
  double g = 9.81;        // [m/s^2]
  double k = 0.0;         // leg stiffness [N/m] (k, or k_tilde = k l0 / (m g); required)
  double mu = 0.5;        // VBLA weight (eq. 1)
  double r_vpp = 0.0;     // CoM-VPP distance [m]
  double gamma = 0.0;     // nominal VPP angle [rad]
  double l_min = 0.1;     // leg bottoms out below this length [m]
  int vbla_timing = 0;    // 0 = continuous, 1 = frozen at apex
  // Flight touch-down search: scan step [s] of the sign search on the foot height, root
  // bracket tolerance [s], longest flight searched [s].
  double flight_scan_step = 0.01;
  double flight_root_tol = 1e-14;
  double flight_max_time = 5.0;
  // Sampling step of flight phases in recorded trajectories [s].
  double traj_flight_dt = 0.005;

  // The declarative spec: the defaults above are the job table's defaults.
  static const ParamSpecBinder<TslipParams>& Spec();
  static ParamTable Table() { return Spec().Table(); }
  static TslipParams FromParams(const ParamSet& p, const std::string& file) {
    return Spec().Make(p, file);
  }
};

// The stance phase as an engine System (hybrid/engine.hpp).
class TslipStance {
 public:
  static constexpr int kDim = 6;
  using State = std::array<double, kDim>;
  enum Index { kX = 0, kY = 1, kPhi = 2, kXd = 3, kYd = 4, kPhid = 5 };
  enum Guard { kTakeOff = 0, kFell = 1, kBottom = 2, kNumGuards = 3 };

  TslipStance(const TslipParams& p, double gamma)
      : p_(p), gamma_(gamma), cg_(std::cos(gamma)), sg_(std::sin(gamma)) {}

  // Leg length, spring force and the GRF components (eq. 2 with the conventions above);
  // tau = hip torque on the leg [N m]. Written once for doubles and for dual numbers
  // (hybrid/dual.hpp), so the flow Jacobian is the derivative of exactly this code; the
  // double instantiation is the same arithmetic as before the template.
  template <class T>
  struct ForcesT {
    T l, fs, fn, tau, fx, fy;
  };
  using Forces = ForcesT<double>;
  template <class T>
  ForcesT<T> ComputeT(const std::array<T, kDim>& s, const T& cg, const T& sg) const {
    using std::cos;
    using std::sin;
    using std::sqrt;
    ForcesT<T> f;
    const T ct = cos(s[kPhi]), st = sin(s[kPhi]);
    const T hx = s[kX] - p_.r_com * ct, hy = s[kY] - p_.r_com * st;  // hip from foot
    f.l = sqrt(hx * hx + hy * hy);
    const T ex = hx / f.l, ey = hy / f.l;  // e_l, foot -> hip
    const T cpsi = ex * ct + ey * st;      // e_l . e_t
    const T spsi = ex * st - ey * ct;      // e_l x e_t
    const T spg = spsi * cg - cpsi * sg;   // sin(psi - gamma)
    const T cpg = cpsi * cg + spsi * sg;   // cos(psi - gamma)
    f.fs = p_.k * (p_.l0 - f.l);
    f.fn = f.fs * (p_.r_com * spsi + p_.r_vpp * spg) / (f.l + p_.r_com * cpsi + p_.r_vpp * cpg);
    f.tau = f.fn * f.l;
    f.fx = f.fs * ex - f.fn * ey;  // e_n = (-e_ly, e_lx)
    f.fy = f.fs * ey + f.fn * ex;
    return f;
  }
  Forces Compute(const State& s) const { return ComputeT<double>(s, cg_, sg_); }

  template <class T>
  void FlowT(const std::array<T, kDim>& s, const T& cg, const T& sg, T* d) const {
    const ForcesT<T> f = ComputeT<T>(s, cg, sg);
    d[kX] = s[kXd];
    d[kY] = s[kYd];
    d[kPhi] = s[kPhid];
    d[kXd] = f.fx / p_.mass;
    d[kYd] = f.fy / p_.mass - p_.g;
    // (foot - CoM) x GRF, the foot at the origin.
    d[kPhid] = (s[kY] * f.fx - s[kX] * f.fy) / p_.inertia;
  }
  void Flow(int, double, const State& s, State& d) const { FlowT<double>(s, cg_, sg_, d.data()); }

  // Sensitivities (hybrid/sensitivity.hpp): df/dx by forward-mode differentiation of FlowT.
  // The forces depend on the configuration (x, y, phi) only, so three dual directions carry
  // every non-trivial entry; the velocity columns are the kinematic identity. The duals'
  // values are the double arithmetic of Flow, so the flow comes out of the same evaluation.
  static constexpr int kParams = 1;  // the VPP angle gamma (the input u)
  void FlowWithJacobian(int, double, const State& s, State& dx, double* J) const {
    using D = hybrid::Dual<3>;
    std::array<D, kDim> xs;
    for (int i = 0; i < kDim; ++i) xs[i] = i < 3 ? D::Var(s[i], i) : D(s[i]);
    std::array<D, kDim> d;
    FlowT<D>(xs, D(cg_), D(sg_), d.data());
    for (int i = 0; i < kDim; ++i) {
      dx[i] = d[i].v;
      for (int j = 0; j < kDim; ++j) J[i * kDim + j] = 0.0;
    }
    for (int i = 0; i < 3; ++i) J[i * kDim + i + 3] = 1.0;
    for (int i = 3; i < kDim; ++i)
      for (int j = 0; j < 3; ++j) J[i * kDim + j] = d[i].d[j];
  }
  void FlowJacobian(int dom, double t, const State& s, double* J) const {
    State dx;
    FlowWithJacobian(dom, t, s, dx, J);
  }
  void FlowParamJacobian(int, double, const State& s, double* P) const {
    using D = hybrid::Dual<1>;
    std::array<D, kDim> xs;
    for (int i = 0; i < kDim; ++i) xs[i] = D(s[i]);
    const D g = D::Var(gamma_, 0);
    std::array<D, kDim> d;
    FlowT<D>(xs, cos(g), sin(g), d.data());
    for (int i = 0; i < kDim; ++i) P[i] = d[i].d[0];
  }
  double GuardGradient(int, int g, double, const State& s, double* dg) const {
    for (int i = 0; i < kDim; ++i) dg[i] = 0.0;
    if (g == kFell) {
      dg[kY] = 1.0;
      return 0.0;
    }
    // Leg length l = |hip - foot|, hip = CoM - r_com (cos phi, sin phi).
    const double c = std::cos(s[kPhi]), sn = std::sin(s[kPhi]);
    const double hx = s[kX] - p_.r_com * c, hy = s[kY] - p_.r_com * sn;
    const double l = std::sqrt(hx * hx + hy * hy);
    dg[kX] = hx / l;
    dg[kY] = hy / l;
    dg[kPhi] = p_.r_com * (hx * sn - hy * c) / l;
    return 0.0;
  }
  // Every stance guard stops without changing the state.
  void ResetJacobian(int, int, double, const State&, double* R) const {
    for (int i = 0; i < kDim * kDim; ++i) R[i] = (i % (kDim + 1) == 0) ? 1.0 : 0.0;
  }

  int NumGuards(int) const { return kNumGuards; }
  hybrid::GuardDirection Direction(int, int g) const {
    return g == kTakeOff ? hybrid::GuardDirection::kRising : hybrid::GuardDirection::kFalling;
  }
  double LegLength(const State& s) const {
    const double hx = s[kX] - p_.r_com * std::cos(s[kPhi]);
    const double hy = s[kY] - p_.r_com * std::sin(s[kPhi]);
    return std::sqrt(hx * hx + hy * hy);
  }
  double GuardValue(int, int g, double, const State& s) const {
    switch (g) {
      case kTakeOff:
        return LegLength(s) - p_.l0;
      case kFell:
        return s[kY];
      default:
        return LegLength(s) - p_.l_min;
    }
  }
  hybrid::Jump OnGuard(int, int g, double, State&) const {
    switch (g) {
      case kTakeOff:
        return hybrid::Jump::Stop(Outcome::kSectionReached);
      case kFell:
        return hybrid::Jump::Stop(Outcome::kFell);
      default:
        return hybrid::Jump::Stop(Outcome::kBottomedOut);
    }
  }

 private:
  TslipParams p_;
  double gamma_, cg_, sg_;
};

class TslipModel : public Model, public VppPosture {
 public:
  enum StateIndex { kY = 0, kPhi = 1, kXdot = 2, kPhidot = 3 };
  // Extras (the step and phase times and the step length are MapResult's standard outputs).
  enum Extra {
    kTdLegAngle = 0,  // leg angle (foot -> hip) from +x at touch-down [rad]
    kToLegAngle,      // leg angle at take-off [rad]
    kToYdot,          // vertical CoM velocity at take-off [m/s]
    kMaxTorque,       // largest |tau| over the stance steps [N m]
    kMinLeg,          // shortest leg length over the stance steps [m]
    kNumExtras
  };

  TslipModel(const TslipParams& p, const hybrid::IntegratorOptions& opt);

  static const ModelInfo& Describe();
  const ModelInfo& Info() const override { return Describe(); }
  int HeightIndex() const override { return kY; }
  Vec NominalInput() const override;
  MapResult Map(const Vec& s, const Vec& u, Trajectory* traj = nullptr) const override;
  // Exact dF/ds and dF/dgamma: stance variational equations (with the VPP angle as a flow
  // parameter), the VBLA touch-down time by the implicit function theorem, flights in
  // closed form.
  bool HasExactJacobian() const override { return true; }
  MapResult MapWithJacobian(const Vec& s, const Vec& u, Mat* dFds, Mat* dFdu) const override;
  std::vector<Vec> NeutralLeftVectors(const Vec& s, const Vec& u) const override;
  std::vector<int> DefaultPinned() const override { return {kY}; }

  // VppPosture (sec. II-D): the symmetric reference S* = [y, pi/2, 0, 0] (gamma* = 0), the
  // reduced state [phi, xdot, phidot] of eq. 7 and eq. 13's final height.
  const VppPosture* AsVppPosture() const override { return this; }
  Vec UprightApex(double y) const override;
  std::vector<int> PostureComponents() const override { return {kPhi, kXdot, kPhidot}; }
  double FinalHeightEstimate(const Vec& s0) const override;

  const TslipParams& params() const { return p_; }
  const hybrid::IntegratorOptions& integrator() const { return opt_; }
  // Unit VBLA leg direction (hip -> foot) for a CoM velocity (eq. 1).
  void LegDirection(double vx, double vy, double* ox, double* oy) const;
  // Total mechanical energy of a stance state [J] (the hip torque does work, so it is not
  // conserved in general; used for eq. 13 and tests).
  double Energy(const TslipStance::State& x) const;

 private:
  TslipParams p_;
  hybrid::IntegratorOptions opt_;
  // Map's body; with dFds (and dFdu) not null also the exact derivatives.
  MapResult MapImpl(const Vec& s, const Vec& u, Trajectory* traj, Mat* dFds, Mat* dFdu) const;
};

}  // namespace hopstab::models
