#include "packages/sea_leg/hop.hpp"

#include <cmath>

namespace hopstab::sea_leg {
namespace {
struct HopObserver {
  const SeaLeg& leg;
  const HopSampler& sampler;
  const RunContext& ctx;
  double peak = 0.0;
  double ratio = 0.0;
  double weight = 0.0;  // m_total g [N]
  void See(int d, double t, const State& x) {
    if (d == kSlipPos || d == kSlipNeg) peak = std::max(peak, std::fabs(leg.FootSpeedX(x)));
    if (d == kStick) {
      // How much of the friction cone the stance uses (0 for a purely vertical push). At a
      // step end the guards were just evaluated at this very point: reuse their forces.
      Vec2 lam;
      if (ctx.last.Holds(d, t, x)) {
        lam = ctx.last.lambda;
      } else {
        Terms tm;
        leg.Evaluate(x, &tm);
        lam = SolveStickInv(tm.M.inverse(), tm.f, tm.ck).lambda;
      }
      if (lam[0] > kLoadedFraction * weight) ratio = std::max(ratio, std::fabs(lam[1]) / lam[0]);
    }
    if (sampler) sampler(d, t, x);
  }
  void Step(int d, double t, const State& x) { See(d, t, x); }
  void Event(int, int, double, const State&) {}
};
}  // namespace

HopResult SimulateHop(const SeaLeg& leg, const State& apex, HoppingController* ctrl,
                      const hybrid::IntegratorOptions& opt, const HopSampler& sampler) {
  HopResult r;
  RunContext ctx;
  ctx.controller = ctrl;
  ctx.stop_at_apex = true;
  MotorCommand hold;
  hold.phi = {apex[kPhiH], apex[kPhiK]};
  if (ctrl != nullptr) {
    ctrl->BeginJump();
    hold = ctrl->FlightCommand();
  }
  ctx.Start(leg, 0.0, hold, apex);
  SeaLegSystem sys(leg, &ctx);
  HopObserver obs{leg, sampler, ctx};
  const SeaLegParams& lp = leg.params();
  obs.weight = (lp.m_b + lp.m_t + lp.m_s) * lp.g;
  if (sampler) sampler(kFlight, 0.0, apex);
  const auto sim = hybrid::Simulate(sys, kFlight, 0.0, apex, opt, obs);
  const ContactLog& log = ctx.log;
  r.events = sim.events;
  r.steps = sim.steps;
  r.rhs_evals = sim.rhs_evals;
  r.touchdowns = log.touchdowns;
  r.liftoffs = log.liftoffs;
  r.slip_phases = log.slip_phases;
  r.impact_loss = log.impact_energy_loss;
  r.peak_slip_speed = std::max(obs.peak, log.peak_slip_speed);
  r.peak_friction_ratio = obs.ratio;
  r.painleve_liftoffs = log.painleve_liftoffs;
  if (log.touchdowns > 0) {
    r.td_time = log.t_touchdown;
    r.impact_lambda_n = log.impact.lambda[0];
    r.impact_lambda_t = log.impact.lambda[1];
    r.impact_lambda_t_stick = log.impact.lambda_stick[1];
    r.sliding_impact = log.impact.sliding;
  }
  if (log.liftoffs > 0) {
    r.stance_time = log.t_liftoff - log.t_touchdown;
    r.slip_distance = log.x_liftoff - log.x_touchdown;
  }
  if (sim.outcome != Outcome::kSectionReached) {
    r.status = Status::Fail(sim.outcome == Outcome::kOk ? Outcome::kInternalError : sim.outcome,
                            std::string("sea_leg hop ended: ") + OutcomeName(sim.outcome));
    return r;
  }
  if (log.touchdowns == 0) {
    r.status = Status::Fail(Outcome::kNoTouchdown, "sea_leg hop: no touch-down before the apex");
    return r;
  }
  r.apex = sim.x;
  r.step_time = sim.t;
  return r;
}

}  // namespace hopstab::sea_leg
