// The hybrid-system engine: integrate a flow, watch the guards, apply resets, report why the
// trajectory ended.
//
// A System is any class with these const members (duck-typed so the model's right-hand side
// inlines into the stepper; see tests/hybrid/ for minimal examples):
//
//   static constexpr int kDim;                                   // continuous state size
//   using State = std::array<double, kDim>;
//   void Flow(int domain, double t, const State& x, State& dxdt) const;
//   int NumGuards(int domain) const;
//   GuardDirection Direction(int domain, int guard) const;
//   double GuardValue(int domain, int guard, double t, const State& x) const;
//   // Called at a located crossing; may change x (the reset map); says what comes next.
//   Jump OnGuard(int domain, int guard, double t, State& x) const;
//
// Optionally also (found by detail::HasGuardValues; without it the engine asks GuardValue once
// per guard, as before):
//
//   // All guard values at once, v[g] = GuardValue(domain, g, t, x) for g < NumGuards(domain);
//   // used at every step end and after resets, so shared work is done once per point.
//   void GuardValues(int domain, double t, const State& x, double* v) const;
//
//   // An upper bound of NumGuards over all domains, if known at compile time: checked
//   // against the engine's guard buffers (kMaxGuards) by a static_assert.
//   static constexpr int kGuardCount;
//
// The guard buffers are fixed arrays of kMaxGuards entries (no allocation per call), so a
// domain with more guards is refused: at compile time through kGuardCount, otherwise when the
// engine enters the domain (std::length_error naming the domain and the count; the runner
// turns it into the point's internal_error, it never overruns the buffers).
//
// Integration uses Boost.Odeint's Dormand-Prince 5(4) dense-output stepper; each crossing is
// located on the stepper's own dense output with Boost.Math's toms748 (PERFORMANCE_FACTS.md:
// a cubic Hermite interpolant is 85x less accurate).
//
// Event semantics (tested in tests/hybrid/engine_test.cpp):
//  - a guard fires when it goes from strictly before its crossing side to the other side in
//    its declared direction; a guard that starts a phase at zero (just after a reset) is not
//    armed until it has been strictly on its before side, so it cannot fire again at once;
//    while such a guard is unarmed, each step's dense output is sampled (kArmSamples points)
//    so that leaving and re-crossing within one step (a ball bouncing in one big step) is
//    still found;
//  - a guard that touches zero without changing side does not fire;
//  - when several guards cross within one step, the earliest crossing is taken; after its
//    reset integration restarts there, so the later ones are found in order;
//  - a guard or state value that is not finite ends the simulation with kNonFinite;
//  - a stop request or the point's wall-clock cap (common/cancel.hpp), polled every
//    cancel::kPollSteps accepted steps and before the first, ends it with kCancelled or
//    kWallTimeLimit.
#pragma once

#include <algorithm>
#include <array>
#include <boost/math/tools/toms748_solve.hpp>
#include <boost/numeric/odeint/stepper/generation.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "common/cancel.hpp"
#include "common/status.hpp"
#include "hybrid/options.hpp"

namespace hopstab::hybrid {

enum class GuardDirection : std::int8_t {
  kRising,   // fires when the value goes from < 0 to > 0
  kFalling,  // fires when the value goes from > 0 to < 0
};

// What happens at a guard crossing: continue in `next_domain`, or stop with `outcome`
// (kSectionReached for the planned end, a failure code otherwise).
struct Jump {
  int next_domain = 0;
  Outcome outcome = Outcome::kOk;  // kOk = continue
  static Jump Continue(int domain) { return {domain, Outcome::kOk}; }
  static Jump Stop(Outcome why) { return {-1, why}; }
  bool stops() const { return outcome != Outcome::kOk; }
};

template <int N>
struct SimResult {
  Outcome outcome = Outcome::kOk;  // why the trajectory ended
  int domain = 0;                  // domain at the end
  int guard = -1;                  // guard that ended it (-1: a cap or non-finite value)
  double t = 0.0;
  std::array<double, N> x{};  // state at the end (after the final guard's reset)
  int steps = 0;              // accepted integration steps
  int events = 0;             // guard crossings handled
  long rhs_evals = 0;         // right-hand-side evaluations
};

// No-op observer. An observer gets every accepted step (t, x) and every event
// (domain, guard, t, state after reset): void Step(int domain, double t, const State& x) and
// void Event(int domain, int guard, double t, const State& x_after).
struct NoObserver {
  template <class State>
  void Step(int, double, const State&) {}
  template <class State>
  void Event(int, int, double, const State&) {}
};

// Capacity of the engine's per-domain guard buffers (see the header comment).
inline constexpr int kMaxGuards = 16;

namespace detail {
inline bool BeforeSide(GuardDirection d, double g) {
  return d == GuardDirection::kRising ? g < 0.0 : g > 0.0;
}
inline bool AfterSide(GuardDirection d, double g) {
  return d == GuardDirection::kRising ? g > 0.0 : g < 0.0;
}
// Does System have the optional GuardValues(domain, t, x, v) (see the header comment)?
template <class System, class = void>
struct HasGuardValues : std::false_type {};
template <class System>
struct HasGuardValues<System, std::void_t<decltype(std::declval<const System&>().GuardValues(
                                  0, 0.0, std::declval<const typename System::State&>(),
                                  static_cast<double*>(nullptr)))>> : std::true_type {};
// Does System declare a compile-time guard count (static constexpr int kGuardCount)?
template <class System, class = void>
struct HasGuardCount : std::false_type {};
template <class System>
struct HasGuardCount<System, std::void_t<decltype(System::kGuardCount)>> : std::true_type {};
// NumGuards(domain), checked against the buffers: a broken contract of the model, so thrown.
template <class System>
int CheckedNumGuards(const System& sys, int domain) {
  const int ng = sys.NumGuards(domain);
  if (ng < 0 || ng > kMaxGuards)
    throw std::length_error("hybrid engine: domain " + std::to_string(domain) + " declares " +
                            std::to_string(ng) + " guards; the engine holds 0 to " +
                            std::to_string(kMaxGuards) + " (raise hybrid::kMaxGuards)");
  return ng;
}
template <size_t N>
bool AllFinite(const std::array<double, N>& x) {
  for (double v : x)
    if (!std::isfinite(v)) return false;
  return true;
}
}  // namespace detail

// Integrate `sys` from (domain, t0, x0) until a guard stops it or a cap is hit.
template <class System, class Observer = NoObserver>
SimResult<System::kDim> Simulate(const System& sys, int domain, double t0,
                                 const typename System::State& x0, const IntegratorOptions& opt,
                                 Observer&& obs = Observer{}) {
  namespace odeint = boost::numeric::odeint;
  using State = typename System::State;
  if constexpr (detail::HasGuardCount<System>::value)
    static_assert(System::kGuardCount >= 0 && System::kGuardCount <= kMaxGuards,
                  "System::kGuardCount exceeds the engine's guard buffers (hybrid::kMaxGuards)");
  constexpr int kArmSamples = 8;  // dense-output samples per step for an unarmed guard

  SimResult<System::kDim> res;
  res.domain = domain;
  res.t = t0;
  res.x = x0;
  long rhs = 0;
  int cur = domain;
  auto rhs_fn = [&sys, &cur, &rhs](const State& x, State& dxdt, double t) {
    ++rhs;
    sys.Flow(cur, t, x, dxdt);
  };

  using Base = odeint::runge_kutta_dopri5<State>;
  auto stepper = opt.max_step > 0.0
                     ? odeint::make_dense_output(opt.atol, opt.rtol, opt.max_step, Base())
                     : odeint::make_dense_output(opt.atol, opt.rtol, Base());

  constexpr bool kBatch = detail::HasGuardValues<System>::value;
  std::array<double, kMaxGuards> gval{};
  std::array<bool, kMaxGuards> armed{};
  // The batch of guard values at one point (kBatch only).
  [[maybe_unused]] std::conditional_t<kBatch, std::array<double, kMaxGuards>, char> gnow;
  // Guards of the current domain, counted (and checked) when the domain is entered.
  int ng = 0;
  auto arm = [&](double t, const State& x) -> bool {
    ng = detail::CheckedNumGuards(sys, cur);
    if constexpr (kBatch) sys.GuardValues(cur, t, x, gnow.data());
    for (int g = 0; g < ng; ++g) {
      if constexpr (kBatch) {
        gval[g] = gnow[g];
      } else {
        gval[g] = sys.GuardValue(cur, g, t, x);
      }
      if (!std::isfinite(gval[g])) return false;
      armed[g] = detail::BeforeSide(sys.Direction(cur, g), gval[g]);
    }
    return true;
  };

  auto finish = [&](Outcome o, int guard, double t, const State& x) {
    res.outcome = o;
    res.domain = cur;
    res.guard = guard;
    res.t = t;
    res.x = x;
    res.rhs_evals = rhs;
    return res;
  };

  if (!detail::AllFinite(x0) || !arm(t0, x0)) return finish(Outcome::kNonFinite, -1, t0, x0);
  double dt = opt.initial_step;
  stepper.initialize(x0, t0, dt);
  State xe;

  while (true) {
    if (res.steps >= opt.max_steps) {
      return finish(Outcome::kStepLimit, -1, stepper.current_time(), stepper.current_state());
    }
    // A stop request or the point's wall-clock cap (common/cancel.hpp), every kPollSteps.
    if (res.steps % cancel::kPollSteps == 0)
      if (const Outcome c = cancel::Poll(); c != Outcome::kOk)
        return finish(c, -1, stepper.current_time(), stepper.current_state());
    const auto [ta, tb] = stepper.do_step(rhs_fn);
    ++res.steps;
    const State& xb = stepper.current_state();
    if (!detail::AllFinite(xb)) return finish(Outcome::kNonFinite, -1, tb, xb);

    // Find the earliest armed guard that crossed within [ta, tb].
    int first = -1;
    double t_first = tb;
    if constexpr (kBatch) sys.GuardValues(cur, tb, xb, gnow.data());
    for (int g = 0; g < ng; ++g) {
      const GuardDirection dir = sys.Direction(cur, g);
      double gb;
      if constexpr (kBatch) {
        gb = gnow[g];
      } else {
        gb = sys.GuardValue(cur, g, tb, xb);
      }
      if (!std::isfinite(gb)) return finish(Outcome::kNonFinite, g, tb, xb);
      // Bracket start: the step start for an armed guard; for an unarmed one, the last
      // sampled point of this step strictly on the before side (if any).
      double ta_g = ta;
      if (!armed[g]) {
        if (detail::BeforeSide(dir, gb)) {
          armed[g] = true;  // now strictly before: the next crossing will fire
          gval[g] = gb;
          continue;
        }
        bool found = false;
        for (int k = 1; k < kArmSamples; ++k) {
          const double ts = ta + (tb - ta) * double(k) / kArmSamples;
          stepper.calc_state(ts, xe);
          const double gs = sys.GuardValue(cur, g, ts, xe);
          if (detail::BeforeSide(dir, gs)) {
            found = true;
            ta_g = ts;
            gval[g] = gs;
          } else if (found && !detail::BeforeSide(dir, gs)) {
            break;
          }
        }
        if (!found || !detail::AfterSide(dir, gb)) {
          gval[g] = gb;
          continue;
        }
      } else if (!detail::AfterSide(dir, gb)) {
        gval[g] = gb;
        continue;
      }
      // Bracketed crossing: locate it on the dense output.
      auto f = [&](double t) {
        stepper.calc_state(t, xe);
        return sys.GuardValue(cur, g, t, xe);
      };
      double fa = gval[g];
      double fb = gb;
      double tc = tb;
      if (fa != 0.0) {
        std::uintmax_t iters = static_cast<std::uintmax_t>(opt.event_max_iter);
        const double tol = opt.event_time_tol;
        auto done = [tol](double a, double b) { return std::fabs(b - a) <= tol; };
        auto br = boost::math::tools::toms748_solve(f, ta_g, tb, fa, fb, done, iters);
        // Take the bracket end on the crossed side, so the guard is not armed after a reset.
        tc = br.second;
      } else {
        tc = ta_g;
      }
      if (first < 0 || tc < t_first) {
        first = g;
        t_first = tc;
      }
    }

    if (first < 0) {
      obs.Step(cur, tb, xb);
      if (tb - t0 > opt.t_max) return finish(Outcome::kTimeLimit, -1, tb, xb);
      continue;
    }

    // Event: reset, then restart the stepper at the crossing.
    stepper.calc_state(t_first, xe);
    obs.Step(cur, t_first, xe);
    const int guard_domain = cur;
    const Jump jump = sys.OnGuard(cur, first, t_first, xe);
    ++res.events;
    if (jump.stops()) return finish(jump.outcome, first, t_first, xe);
    cur = jump.next_domain;
    obs.Event(guard_domain, first, t_first, xe);
    if (res.events >= opt.max_events) return finish(Outcome::kStepLimit, first, t_first, xe);
    if (!detail::AllFinite(xe) || !arm(t_first, xe))
      return finish(Outcome::kNonFinite, -1, t_first, xe);
    // Restart no larger than the initial step: the step size before the event says nothing
    // about the dynamics after the reset (and a huge first step could hide a guard that
    // leaves zero and comes back within it).
    dt =
        std::max(std::min(stepper.current_time_step(), opt.initial_step), 1e3 * opt.event_time_tol);
    stepper.initialize(xe, t_first, dt);
  }
}

}  // namespace hopstab::hybrid
