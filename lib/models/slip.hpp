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

namespace hopstab::models {

struct SlipParams {
  double mass = 80.0;      // M [kg]
  double l0 = 1.0;         // rest length [m]
  double g = 9.81;         // gravity [m/s^2]
  double k = 0.0;          // stiffness [N/m] (from k or gamma = k l0 / (M g))
  double theta_td = 0.0;   // nominal touch-down angle [rad]
  double l_min = 0.0;      // leg length at which the leg bottoms out [m]

  static const ParamTable& Table();
  static SlipParams FromParams(const ParamSet& p, const std::string& file);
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
      case kTakeOff: return std::sqrt(s[kX] * s[kX] + s[kY] * s[kY]) - p_.l0;
      case kFell: return s[kY];
      case kBackwards: return s[kXd];
      default: return std::sqrt(s[kX] * s[kX] + s[kY] * s[kY]) - p_.l_min;
    }
  }
  hybrid::Jump OnGuard(int, int g, double, State&) const {
    switch (g) {
      case kTakeOff: return hybrid::Jump::Stop(Outcome::kSectionReached);
      case kFell: return hybrid::Jump::Stop(Outcome::kFell);
      case kBackwards: return hybrid::Jump::Stop(Outcome::kWentBackwards);
      default: return hybrid::Jump::Stop(Outcome::kBottomedOut);
    }
  }

 private:
  SlipParams p_;
  double k_over_m_;
};

class SlipModel : public Model {
 public:
  enum StateIndex { kY = 0, kXdot = 1 };
  // Extras reported by Map(), in this order.
  enum Extra {
    kTdTime = 0,  // apex -> touch-down [s]
    kTdX,         // mass x relative to the foot at touch-down [m]
    kTdY,
    kTdYdot,
    kStanceTime,  // touch-down -> take-off [s]
    kToX,         // mass x relative to the foot at take-off [m]
    kToY,
    kToXdot,
    kToYdot,
    kThetaTo,     // take-off leg angle [rad]
    kStepTime,    // apex -> apex [s]
    kStepLength,  // apex -> apex horizontal distance [m]
    kNumExtras
  };

  SlipModel(const SlipParams& p, const hybrid::IntegratorOptions& opt);

  const std::string& Name() const override;
  const std::vector<Component>& State() const override;
  const std::vector<Component>& Inputs() const override;
  const std::vector<Component>& Extras() const override;
  Vec NominalInput() const override;
  MapResult Map(const Vec& s, const Vec& u, Trajectory* traj = nullptr) const override;
  std::vector<Vec> NeutralLeftVectors(const Vec& s, const Vec& u) const override;
  std::vector<int> DefaultPinned() const override { return {kY}; }

  const SlipParams& params() const { return p_; }
  // Total mechanical energy of a stance state [J] (for tests and bookkeeping).
  double Energy(const SlipStance::State& x) const;

 private:
  SlipParams p_;
  hybrid::IntegratorOptions opt_;
  SlipStance stance_;
};

}  // namespace hopstab::models
