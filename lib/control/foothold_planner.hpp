// Foothold placement over a planning horizon (Piovan & Byl, sec. V-C, eq. (17)) for the active
// SLIP. At apex n (forward position x_n, state s_n) the planner chooses the inputs of the next N
// steps, u_1..u_N (3N values, each within the apex-control bounds), minimising with the inner
// model (approximate or numerical stance, control::MapView)
//   J_N^f = sum_i d_i^2 + w_y sum_i (y_i - y_des)^2 + w_xdot (xdot_N - xdot_{N-1})^2,
// d_i = distance from the foot's touch-down point of step i to the NEAREST allowed foothold
// (so footholds may be skipped, as the paper allows), and applies u_1. Foot position:
//   x^f = x_a + xdot_a t_td + (-l0 cos(theta_td)),
// t_td the apex-to-touch-down time of the map (extra td_time): the paper's formula with our
// angle convention (theta_td from +x, > 90 deg = foot ahead). The apex positions x_i follow from
// the step_length extra. A failed inner step within the horizon costs opt_fail_cost per
// remaining step. Optional apex-state box (state_lower/upper, per section component; default
// unbounded): every predicted apex of the horizon outside it adds
//   w_bound * sum_c (distance of s_i,c outside [lower_c, upper_c])^2,
// which keeps plans inside the state domain where the inner map is trusted (our reading for
// the approximate map: Table I's apex domain y in [1, 2.5] m, xdot in [0.5, 3] m/s, the
// domain of the paper's error study, Fig. 9). Without it, plans on the approximate map may
// aim at near-zero apex speeds (Fig. 18: predicted 0.19 m/s at step 12), which the map's
// speed error (up to 0.18 m/s along that run) turns into a plant that goes backwards.
// Nelder-Mead over 3N variables starts from the previous plan shifted by one step (its last
// step repeated; the nominal input at the first apex). When that plan fails inside the horizon
// the start is the greedy plan instead (built one step at a time, each a horizon-1 search from
// the predicted apex, with restarts on the bound-box diagonal when a step finds no feasible
// input). Decide() fails (kOptimizerFailed) when no plan found has a first step that succeeds
// in the inner model (the plant is then not stepped with it).
//
// The forward position is not part of the section state: the caller reports each executed
// step's length with Advance(). ControllerState::memory = [x | previous plan (3N)].
#pragma once

#include <vector>

#include "control/apex_control.hpp"

namespace hopstab::control {

struct FootholdOptions {
  ApexControlOptions apex;        // inner map, input bounds, Nelder-Mead knobs
  int horizon = 1;                // N
  double w_y = 0.8;               // Fig. 18
  double w_xdot = 1.0;            // Fig. 18
  double y_des = 1.4;             // desired apex height [m] (Fig. 18)
  std::vector<double> footholds;  // allowed touch-down positions [m], increasing
  Vec state_lower, state_upper;   // predicted-apex box (empty = unbounded), section units
  double w_bound = 100.0;         // weight of the squared box violation [1/unit^2]
};

class FootholdPlanner : public Controller {
 public:
  // Throws ConfigError when `probe` is not the active SLIP.
  FootholdPlanner(FootholdOptions o, const models::Model& probe, const std::string& file);
  ControllerState Start(const models::Model& m, const Vec& s0) const override;
  Status Decide(const models::Model& m, const Vec& s, ControllerState& st, Vec* u,
                DecisionInfo* info) const override;
  // The executed step moved the apex forward by `step_length`.
  static void Advance(ControllerState& st, double step_length) { st.memory[0] += step_length; }
  // Touch-down foot position of a step from apex (x, s) with input u and its td_time.
  double FootX(double x, const Vec& s, const Vec& u, double td_time) const;
  // Distance from x_f to the nearest allowed foothold.
  double NearestDistance(double x_f) const;
  // w_bound times the squared distance of apex s outside [state_lower, state_upper].
  double BoxPenalty(const Vec& s) const;

 private:
  FootholdOptions o_;
  const models::FootPlacement* feet_ = nullptr;  // the probe's (models are immutable)
};

}  // namespace hopstab::control
