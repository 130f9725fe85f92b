// One-step apex control (Piovan & Byl, sec. V-A) and the adaptive steady-state law (sec. V-B),
// generic over the model.
//
// At apex s_n the controller chooses the input u (for the active SLIP: theta_td, l_c1, l_c2)
// within bounds to minimise the percentage distance of eq. (14) between the apex predicted by
// its inner model, s_{n+1} = F_inner(s_n, u), and a desired apex s_des:
//   J = 100 sqrt( sum_c ((s_{n+1,c} - s_des,c) / scale_c)^2 ),
// with scale_y = l0 and scale_xdot = l0 / tau in the paper (l0 = 1 m, tau = 1 s: the default
// scales are 1 in the component's unit). The minimiser is NLopt's bounded Nelder-Mead
// (LN_NELDERMEAD with lower/upper bounds; the paper used a constrained fminsearch), started
// from the model's nominal input clamped into the bounds (opt_start = nominal, default) or from
// the previous decision (opt_start = previous). With three inputs and two apex components the
// minimisers form a curve; a fixed start makes the chosen point (and so the inner model's
// error) a smooth function of the state, which the adaptive law needs. When no input of a search
// gives a successful inner step, the search is restarted (up to `opt_restarts` times) from the
// points lo + f (hi - lo), f = (j + 1/2) / restarts, on the diagonal of the bound box
// (deterministic). An inner step that fails (fall, bottoming out, saturation infeasibility, ...)
// costs `opt_fail_cost`. DecisionInfo::iterations counts objective evaluations (NLopt does not
// expose Nelder-Mead iterations); DecisionInfo::cost is the optimiser's J (predicted by the
// inner model, against the desired apex used at this decision).
//
// Inner model (`inner_map`): the plant's own map (`plant`), or, for models that offer two
// stance maps (the active SLIP: models::AslipModel::MapApproximate / MapNumerical), one of them
// regardless of the plant's `stance` parameter; `auto` = approximate where the model has it,
// else the plant. So the inner model is always "the plant's parameters with the chosen map".
//
// Adaptive law (sec. V-B, eqs. (15)-(16)): with the target s_des,0 and the apex s_n seen at
// decision n, Delta_n = s_n - s_des,0 and the desired apex used for the step n -> n+1 is
//   s_des,n+1 = s_des,n - sigma o Delta_n     (componentwise gains sigma_c, paper 0 < sigma < 1),
// starting from s_des,0. sigma = 0 keeps s_des = s_des,0: exactly the one-step controller.
//
// Default input bounds (keys u<i>_min/max = -inf/+inf mean "model default"): for the active
// SLIP theta_td in [85, 170] deg (the range of Fig. 10) and l_c1, l_c2 in [-l_c_max, l_c_max]
// (Table I); for other models unbounded.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/params.hpp"
#include "control/controller.hpp"
#include "models/model.hpp"

namespace hopstab::control {

enum class InnerMap { kAuto = 0, kApproximate = 1, kNumerical = 2, kPlant = 3 };

// The plant seen through one of its maps: forwards everything but Map(). Cheap (holds a
// reference); build one per decision.
class MapView : public models::Model {
 public:
  MapView(const models::Model& plant, InnerMap which);
  const models::ModelInfo& Info() const override { return plant_.Info(); }
  int HeightIndex() const override { return plant_.HeightIndex(); }
  models::Vec NominalInput() const override { return plant_.NominalInput(); }
  void DefaultInputBounds(Vec* lower, Vec* upper) const override {
    plant_.DefaultInputBounds(lower, upper);
  }
  const models::FootPlacement* AsFootPlacement() const override { return plant_.AsFootPlacement(); }
  models::MapResult Map(const Vec& s, const Vec& u,
                        models::Trajectory* traj = nullptr) const override;

  // Whether `plant` offers the map `which` (kAuto and kPlant always do).
  static bool Supports(const models::Model& plant, InnerMap which);

 private:
  const models::Model& plant_;
  InnerMap which_;
  const models::ApproximateStanceMap* approx_;  // the plant's, or null
};

// Knobs of the one-step optimisation (defaults documented in Table()).
struct ApexControlOptions {
  InnerMap inner = InnerMap::kAuto;
  Vec lower, upper;         // input bounds (resolved: finite or +-inf)
  Vec scale;                // eq. (14) scale per section-state component
  double xtol_rel = 1e-8;   // Nelder-Mead relative input tolerance
  double ftol_abs = 1e-9;   // absolute J tolerance [%]
  double stop_cost = 1e-6;  // stop as soon as J <= this [%]
  int max_evals = 600;      // objective evaluations per decision
  double init_step = 0.1;   // initial simplex step, fraction of each bound range
  double fail_cost = 1e4;   // J of an inner step that fails [%]
  bool warm_start = false;  // start from the previous decision (else the nominal input)
  int restarts = 4;
  int polish = 3;  // fresh-simplex restarts from the best point while J improves           // extra
                   // starts when no evaluated input gave a successful step

  // Keys: inner_map, u1_min .. u4_max (input bounds by input order, 1-based), scale_<state
  // component>, opt_xtol_rel, opt_ftol_abs, opt_stop_cost, opt_max_evals, opt_init_step,
  // opt_fail_cost, opt_restarts, opt_polish, opt_start. `state` names the model's section-state
  // components.
  static ParamTable Table(const std::vector<models::Component>& state);
  // Resolves bounds against `probe` (model defaults for infinite keys). Throws ConfigError when
  // the inner map is not offered by the model or the model has more than 4 inputs.
  static ApexControlOptions FromParams(const ParamSet& p, const models::Model& probe,
                                       const std::string& file);
};

// Eq. (14): 100 sqrt(sum_c ((s_c - des_c) / scale_c)^2).
double ApexCost(const Vec& s, const Vec& des, const Vec& scale);

struct ApexSolution {
  Vec u;            // best input found (inside the bounds)
  Vec predicted;    // F_inner(s, u) (empty if even the best step failed)
  double cost = 0;  // J at u
  int evals = 0;    // objective evaluations
};

// The one-step problem: minimise J(F_inner(s, u), des) over u in bounds from `u0`.
// Fails (kOptimizerFailed) only when no evaluated input gave a successful inner step.
Status SolveApex(const models::Model& inner, const Vec& s, const Vec& des, const Vec& u0,
                 const ApexControlOptions& o, ApexSolution* out);

// One-step apex control (sigma empty or zero) and the adaptive law (sigma != 0).
// ControllerState::memory = [s_des,0 (ns) | s_des used at the last decision (ns) |
// last input (ni)].
class ApexController : public Controller {
 public:
  // `target` = s_des,0; empty = the initial apex of each run (steady-state hopping at s0).
  ApexController(ApexControlOptions o, Vec target, Vec sigma = {});
  ControllerState Start(const models::Model& m, const Vec& s0) const override;
  Status Decide(const models::Model& m, const Vec& s, ControllerState& st, Vec* u,
                DecisionInfo* info) const override;

  // Views into ControllerState::memory.
  static Vec Target(const ControllerState& st, int ns) { return st.memory.head(ns); }
  static Vec Desired(const ControllerState& st, int ns) { return st.memory.segment(ns, ns); }
  const ApexControlOptions& options() const { return o_; }

 private:
  ApexControlOptions o_;
  Vec target_, sigma_;
};

}  // namespace hopstab::control
