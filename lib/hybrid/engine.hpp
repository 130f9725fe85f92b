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
#include "hybrid/bracket_root.hpp"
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

// The guards of the current domain between steps: which are armed, their last values, and
// the search of each step for the earliest crossing. Shared by Simulate and
// SimulateSensitivity (hybrid/sensitivity.hpp), whose events must agree bit for bit.
template <class System>
class GuardWatch {
 public:
  using State = typename System::State;
  // What Scan found: the earliest crossing guard (-1: none) and its time, or a guard whose
  // value at the step end is not finite.
  struct Crossing {
    int guard = -1;
    double t = 0.0;
    int non_finite = -1;
  };

  // Enters domain `d` at (t, x): counts (and checks) its guards and arms those strictly
  // before their crossing side. False when a guard value is not finite.
  bool Enter(const System& sys, int d, double t, const State& x) {
    ng_ = CheckedNumGuards(sys, d);
    if constexpr (kBatch) sys.GuardValues(d, t, x, gnow_.data());
    for (int g = 0; g < ng_; ++g) {
      if constexpr (kBatch) {
        gval_[g] = gnow_[g];
      } else {
        gval_[g] = sys.GuardValue(d, g, t, x);
      }
      if (!std::isfinite(gval_[g])) return false;
      armed_[g] = BeforeSide(sys.Direction(d, g), gval_[g]);
    }
    return true;
  }

  // The earliest armed guard of domain `d` that crossed within the step [ta, tb] ending at
  // xb; `at(t)` gives the step's dense-output state at t.
  template <class At>
  Crossing Scan(const System& sys, int d, double ta, double tb, const State& xb, At&& at,
                const IntegratorOptions& opt) {
    Crossing c;
    c.t = tb;
    if constexpr (kBatch) sys.GuardValues(d, tb, xb, gnow_.data());
    for (int g = 0; g < ng_; ++g) {
      const GuardDirection dir = sys.Direction(d, g);
      double gb;
      if constexpr (kBatch) {
        gb = gnow_[g];
      } else {
        gb = sys.GuardValue(d, g, tb, xb);
      }
      if (!std::isfinite(gb)) {
        c.non_finite = g;
        return c;
      }
      // Bracket start: the step start for an armed guard; for an unarmed one, the last
      // sampled point of this step strictly on the before side (if any).
      double ta_g = ta;
      if (!armed_[g]) {
        if (BeforeSide(dir, gb)) {
          armed_[g] = true;  // now strictly before: the next crossing will fire
          gval_[g] = gb;
          continue;
        }
        bool found = false;
        for (int k = 1; k < kArmSamples; ++k) {
          const double ts = ta + (tb - ta) * double(k) / kArmSamples;
          const double gs = sys.GuardValue(d, g, ts, at(ts));
          if (BeforeSide(dir, gs)) {
            found = true;
            ta_g = ts;
            gval_[g] = gs;
          } else if (found && !BeforeSide(dir, gs)) {
            break;
          }
        }
        if (!found || !AfterSide(dir, gb)) {
          gval_[g] = gb;
          continue;
        }
      } else if (!AfterSide(dir, gb)) {
        gval_[g] = gb;
        continue;
      }
      // Bracketed crossing: locate it on the dense output.
      auto f = [&](double t) { return sys.GuardValue(d, g, t, at(t)); };
      double fa = gval_[g];
      double fb = gb;
      double tc = tb;
      if (fa != 0.0) {
        // Take the bracket end on the crossed side, so the guard is not armed after a reset.
        tc = BracketRoot(f, ta_g, tb, fa, fb, opt.event_time_tol, opt.event_max_iter).second;
      } else {
        tc = ta_g;
      }
      if (c.guard < 0 || tc < c.t) {
        c.guard = g;
        c.t = tc;
      }
    }
    return c;
  }

 private:
  static constexpr int kArmSamples = 8;  // dense-output samples per step for an unarmed guard
  static constexpr bool kBatch = HasGuardValues<System>::value;
  int ng_ = 0;  // guards of the current domain, counted (and checked) by Enter
  std::array<double, kMaxGuards> gval_{};
  std::array<bool, kMaxGuards> armed_{};
  std::array<double, kMaxGuards> gnow_{};  // the batch of guard values at one point (kBatch)
};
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

  detail::GuardWatch<System> guards;

  auto finish = [&](Outcome o, int guard, double t, const State& x) {
    res.outcome = o;
    res.domain = cur;
    res.guard = guard;
    res.t = t;
    res.x = x;
    res.rhs_evals = rhs;
    return res;
  };

  if (!detail::AllFinite(x0) || !guards.Enter(sys, cur, t0, x0))
    return finish(Outcome::kNonFinite, -1, t0, x0);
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

    const auto c = guards.Scan(
        sys, cur, ta, tb, xb,
        [&](double t) -> const State& {
          stepper.calc_state(t, xe);
          return xe;
        },
        opt);
    if (c.non_finite >= 0) return finish(Outcome::kNonFinite, c.non_finite, tb, xb);
    const int first = c.guard;
    const double t_first = c.t;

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
    if (!detail::AllFinite(xe) || !guards.Enter(sys, cur, t_first, xe))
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
