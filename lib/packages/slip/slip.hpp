// Passive SLIP: point mass M on a massless linear spring leg (stiffness k, rest length l0).
// Piovan & Byl, section II-A.
//
// Section state s = [y, xdot]  (apex height [m], forward speed at apex [m/s]).
// Input       u = [theta_td]  (touch-down leg angle [rad], measured counter-clockwise from the
//                              +x axis at the foot to the mass, so theta_td > 90 deg places
//                              the foot ahead of the mass; paper Fig. 1).
// Stance state (engine): [x, y, xdot, ydot] with x measured from the foot; integrated in
// Cartesian coordinates (tests integrate the polar form (1)-(2) independently).
// Flight is ballistic and solved in closed form: apex -> touch-down at y = l0 sin(theta_td),
// take-off -> apex at ydot = 0.
//
// Energy is conserved, so the map has a neutral direction: the energy gradient
// w = [g, xdot] is a left eigenvector with eigenvalue 1. Fixed points pin y and solve for xdot.
#pragma once

#include <array>

#include "hybrid/engine.hpp"
#include "models/model.hpp"
#include "models/spec.hpp"

namespace hopstab::models {

// The defaults here are the job table's defaults (models/spec.hpp reads them).
struct SlipParams {
  double mass = 80.0;  // M [kg]
  double l0 = 1.0;     // rest length [m]
  double g = 9.81;     // gravity [m/s^2]
  double k = 0.0;      // stiffness [N/m] (k, or gamma = k l0 / (M g))
  double theta_td = 110.0 * 3.14159265358979323846 / 180.0;  // nominal touch-down angle [rad]
  double l_min = 0.1;  // leg length at which it bottoms out [m]

  static const ParamSpecBinder<SlipParams>& Spec();
  static ParamTable Table() { return Spec().Table(); }
  static SlipParams FromParams(const ParamSet& p, const std::string& file) {
    return Spec().Make(p, file);
  }
};

// The stance phase as an engine System (see hybrid/engine.hpp).
class SlipStance {
 public:
  static constexpr int kDim = 4;
  using State = std::array<double, kDim>;
  enum Index { kX = 0, kY = 1, kXd = 2, kYd = 3 };
  enum Guard { kTakeOff = 0, kFell = 1, kBackwards = 2, kBottom = 3 };

  explicit SlipStance(const SlipParams& p) : p_(p), k_over_m_(p.k / p.mass) {}
  void Flow(int, double, const State& s, State& d) const {
    const double r = std::sqrt(s[kX] * s[kX] + s[kY] * s[kY]);
    const double a = k_over_m_ * (p_.l0 - r) / r;  // spring force / (M r)
    d[kX] = s[kXd];
    d[kY] = s[kYd];
    d[kXd] = a * s[kX];
    d[kYd] = a * s[kY] - p_.g;
  }
  int NumGuards(int) const { return 4; }
  hybrid::GuardDirection Direction(int, int g) const {
    return g == kTakeOff ? hybrid::GuardDirection::kRising : hybrid::GuardDirection::kFalling;
  }
  double GuardValue(int, int g, double, const State& s) const {
    switch (g) {
      case kTakeOff:
        return std::sqrt(s[kX] * s[kX] + s[kY] * s[kY]) - p_.l0;
      case kFell:
        return s[kY];
      case kBackwards:
        return s[kXd];
      default:
        return std::sqrt(s[kX] * s[kX] + s[kY] * s[kY]) - p_.l_min;
    }
  }
  // Sensitivities (hybrid/sensitivity.hpp). With a = (k/M)(l0/r - 1), the flow is
  // xdd = a x, ydd = a y - g, and da/dx = -(k/M) l0 x / r^3 (same for y).
  void FlowJacobian(int, double, const State& s, double* J) const {
    const double r2 = s[kX] * s[kX] + s[kY] * s[kY];
    const double r = std::sqrt(r2);
    const double a = k_over_m_ * (p_.l0 - r) / r;
    const double c = -k_over_m_ * p_.l0 / (r2 * r);
    const double ax = c * s[kX], ay = c * s[kY];
    // clang-format off
    const double rows[16] = {0, 0, 1, 0,
                             0, 0, 0, 1,
                             a + s[kX] * ax, s[kX] * ay, 0, 0,
                             s[kY] * ax, a + s[kY] * ay, 0, 0};
    // clang-format on
    for (int i = 0; i < 16; ++i) J[i] = rows[i];
  }
  double GuardGradient(int, int g, double, const State& s, double* dg) const {
    for (int i = 0; i < kDim; ++i) dg[i] = 0.0;
    if (g == kFell) {
      dg[kY] = 1.0;
    } else if (g == kBackwards) {
      dg[kXd] = 1.0;
    } else {  // take-off and bottom-out: r - const
      const double r = std::sqrt(s[kX] * s[kX] + s[kY] * s[kY]);
      dg[kX] = s[kX] / r;
      dg[kY] = s[kY] / r;
    }
    return 0.0;
  }
  // Every guard stops the stance without changing the state.
  void ResetJacobian(int, int, double, const State&, double* R) const {
    for (int i = 0; i < kDim * kDim; ++i) R[i] = (i % (kDim + 1) == 0) ? 1.0 : 0.0;
  }
  hybrid::Jump OnGuard(int, int g, double, State&) const {
    switch (g) {
      case kTakeOff:
        return hybrid::Jump::Stop(Outcome::kSectionReached);
      case kFell:
        return hybrid::Jump::Stop(Outcome::kFell);
      case kBackwards:
        return hybrid::Jump::Stop(Outcome::kWentBackwards);
      default:
        return hybrid::Jump::Stop(Outcome::kBottomedOut);
    }
  }

 private:
  SlipParams p_;
  double k_over_m_;
};

class SlipModel : public Model, public FootPlacement {
 public:
  enum StateIndex { kY = 0, kXdot = 1 };
  // Extras reported by Map(), in this order (the step and phase times and the step length
  // are MapResult's standard outputs).
  enum Extra {
    kTdX = 0,  // mass x relative to the foot at touch-down [m]
    kTdY,
    kTdYdot,
    kToX,  // mass x relative to the foot at take-off [m]
    kToY,
    kToXdot,
    kToYdot,
    kThetaTo,  // take-off leg angle [rad]
    kNumExtras
  };

  SlipModel(const SlipParams& p, const hybrid::IntegratorOptions& opt);

  // The package's declaration: name, state, inputs, extras, outputs, capabilities.
  static const ModelInfo& Describe();
  const ModelInfo& Info() const override { return Describe(); }
  int HeightIndex() const override { return kY; }
  Vec NominalInput() const override;
  MapResult Map(const Vec& s, const Vec& u, Trajectory* traj = nullptr) const override;
  // Exact dF/ds and dF/dtheta_td: stance sensitivities, the ballistic phases in closed form.
  bool HasExactJacobian() const override { return true; }
  MapResult MapWithJacobian(const Vec& s, const Vec& u, Mat* dFds, Mat* dFdu) const override;
  std::vector<Vec> NeutralLeftVectors(const Vec& s, const Vec& u) const override;
  std::vector<int> DefaultPinned() const override { return {kY}; }
  const FootPlacement* AsFootPlacement() const override { return this; }
  // The foot lands l0 cos(theta_td) behind the mass at touch-down (Fig. 1).
  double FootX(double x_apex, const Vec& s, const Vec& u, double td_time) const override {
    return x_apex + s[kXdot] * td_time - p_.l0 * std::cos(u[0]);
  }

  const SlipParams& params() const { return p_; }
  // Total mechanical energy of a stance state [J] (for tests and bookkeeping).
  double Energy(const SlipStance::State& x) const;

 private:
  SlipParams p_;
  hybrid::IntegratorOptions opt_;
  SlipStance stance_;
  // Map's body; with `jac` (3 columns: d/dy, d/dxdot, d/dtheta_td, row-major 2 x 3) also the
  // exact derivatives.
  MapResult MapImpl(const Vec& s, const Vec& u, Trajectory* traj, double* jac) const;
};

}  // namespace hopstab::models
