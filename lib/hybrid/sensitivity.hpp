// First-order sensitivities of a hybrid trajectory: the variational equations integrated
// alongside the state, with the saltation (event-time) correction at every guard crossing.
// Used for exact return-map Jacobians (issue 17); models without the members below keep
// finite differences.
//
// A System that supports sensitivities has, besides the members hybrid/engine.hpp asks for
// (found by HasSensitivities at compile time):
//
//   // df/dx at (t, x), row-major kDim x kDim: J[i * kDim + j] = d f_i / d x_j.
//   void FlowJacobian(int domain, double t, const State& x, double* J) const;
//   // dg/dx of guard `guard` (kDim values); returns dg/dt (0 for a time-independent guard).
//   double GuardGradient(int domain, int guard, double t, const State& x, double* dg) const;
//   // d(reset)/dx at the crossing, row-major kDim x kDim (the identity when OnGuard leaves x).
//   void ResetJacobian(int domain, int guard, double t, const State& x, double* R) const;
//
// optionally, when the Jacobian's evaluation gives the flow for free (dual numbers), and it is
// then used in place of Flow + FlowJacobian (it must give Flow's values bit for bit):
//
//   void FlowWithJacobian(int domain, double t, const State& x, State& dxdt, double* J) const;
//
// and optionally, for flows that depend on parameters p (e.g. the TSLIP's VPP angle):
//
//   static constexpr int kParams;
//   // df/dp, row-major kDim x kParams.
//   void FlowParamJacobian(int domain, double t, const State& x, double* P) const;
//
// SimulateSensitivity<M, P> propagates an N x M seed matrix S = dx/dq for M directions q
// (S0 = dx0/dq: the caller's chain rule from its parameters to the initial state); the last P
// columns are parameter columns, q_{M-P+j} = p_j, which get the forcing df/dp_j.
//
// The state trajectory is bit-for-bit the one of hybrid::Simulate: step-size control looks at
// the state components only (SensitivityErrorChecker), the Runge-Kutta arithmetic is
// component-wise, and events are located on the same dense output with the same tolerances.
// So the map value of a model's MapWithJacobian equals its Map, and the sensitivities are those
// of the same discrete steps (tests/hybrid/sensitivity_test.cpp checks both).
//
// At a crossing of guard g at time tc (g(tc, x(tc)) = 0) the crossing time moves with q:
//   dtc/dq = -(dg/dx S + 0) / (dg/dx f^- + dg/dt)                          (1)
// and the sensitivity just after the reset R (continuing in the next domain with flow f^+) is
//   S^+ = DR (S + f^- dtc/dq) - f^+ dtc/dq                                   (2)
// (the saltation matrix applied to S; Aizerman & Gantmacher 1958, Hiskens & Pai 2000 eq. 12).
// At the final (stopping) guard the result is DR (S + f^- dtc/dq): the derivative of the state
// at the event, the event time moving with q, and dt_end/dq = dtc/dq is returned too.
#pragma once

#include <algorithm>
#include <array>
#include <boost/numeric/odeint/stepper/controlled_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/dense_output_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "hybrid/engine.hpp"

namespace hopstab::hybrid {

namespace detail {
template <class System, class = void>
struct HasFlowJacobian : std::false_type {};
template <class System>
struct HasFlowJacobian<System, std::void_t<decltype(std::declval<const System&>().FlowJacobian(
                                   0, 0.0, std::declval<const typename System::State&>(),
                                   static_cast<double*>(nullptr)))>> : std::true_type {};
template <class System, class = void>
struct HasGuardGradient : std::false_type {};
template <class System>
struct HasGuardGradient<System, std::void_t<decltype(std::declval<const System&>().GuardGradient(
                                    0, 0, 0.0, std::declval<const typename System::State&>(),
                                    static_cast<double*>(nullptr)))>> : std::true_type {};
template <class System, class = void>
struct HasResetJacobian : std::false_type {};
template <class System>
struct HasResetJacobian<System, std::void_t<decltype(std::declval<const System&>().ResetJacobian(
                                    0, 0, 0.0, std::declval<const typename System::State&>(),
                                    static_cast<double*>(nullptr)))>> : std::true_type {};
template <class System, class = void>
struct HasFlowWithJacobian : std::false_type {};
template <class System>
struct HasFlowWithJacobian<
    System, std::void_t<decltype(std::declval<const System&>().FlowWithJacobian(
                0, 0.0, std::declval<const typename System::State&>(),
                std::declval<typename System::State&>(), static_cast<double*>(nullptr)))>>
    : std::true_type {};
template <class System, class = void>
struct ParamCount : std::integral_constant<int, 0> {};
template <class System>
struct ParamCount<System, std::void_t<decltype(System::kParams)>>
    : std::integral_constant<int, System::kParams> {};
}  // namespace detail

// Does System provide what SimulateSensitivity needs (see the header comment)?
template <class System>
inline constexpr bool HasSensitivities = detail::HasFlowJacobian<System>::value&&
    detail::HasGuardGradient<System>::value&& detail::HasResetJacobian<System>::value;

// Odeint's default error norm restricted to the first N components of the augmented state,
// so the step sizes (and hence the state trajectory) are those of the plain integration. The
// arithmetic is exactly boost's default_error_checker/rel_error with a_x = a_dxdt = 1.
template <int N>
class SensitivityErrorChecker {
 public:
  SensitivityErrorChecker(double eps_abs = 1e-6, double eps_rel = 1e-6)
      : eps_abs_(eps_abs), eps_rel_(eps_rel) {}
  template <class Algebra, class State, class Deriv, class Err, class Time>
  double error(Algebra&, const State& x_old, const Deriv& dxdt_old, Err& x_err, Time dt) const {
    const double a_dxdt = 1.0 * std::abs(dt);
    double m = 0.0;
    for (int i = 0; i < N; ++i) {
      const double e =
          std::abs(x_err[i]) /
          (eps_abs_ + eps_rel_ * (1.0 * std::abs(x_old[i]) + a_dxdt * std::abs(dxdt_old[i])));
      m = std::max(m, e);
    }
    return m;
  }

 private:
  double eps_abs_, eps_rel_;
};

template <int N, int M>
struct SensResult {
  SimResult<N> sim;
  std::array<double, N * M> S{};   // dx_end/dq, row-major N x M
  std::array<double, M> dt_end{};  // d t_end / dq (the final crossing time's sensitivity)
};

// Integrate `sys` and the sensitivities S (seed S0 = dx0/dq) from (domain, t0, x0) until a
// guard stops it or a cap is hit. Same outcomes and state as hybrid::Simulate.
// The observer gets the same calls as from Simulate (state only).
template <int M, int P = 0, class System, class Observer = NoObserver>
SensResult<System::kDim, M> SimulateSensitivity(const System& sys, int domain, double t0,
                                                const typename System::State& x0,
                                                const std::array<double, System::kDim * M>& S0,
                                                const IntegratorOptions& opt,
                                                Observer&& obs = Observer{}) {
  static_assert(HasSensitivities<System>, "System lacks FlowJacobian/GuardGradient/ResetJacobian");
  static_assert(P >= 0 && P <= M && P <= detail::ParamCount<System>::value,
                "more parameter columns than the System's kParams");
  namespace odeint = boost::numeric::odeint;
  constexpr int N = System::kDim;
  constexpr int kAug = N + N * M;
  constexpr int kNp = detail::ParamCount<System>::value;
  using State = typename System::State;
  using Aug = std::array<double, kAug>;

  SensResult<N, M> out;
  SimResult<N>& res = out.sim;
  res.domain = domain;
  res.t = t0;
  res.x = x0;
  out.S = S0;
  long rhs = 0;
  int cur = domain;
  auto state_of = [](const Aug& a) {
    State x;
    std::copy(a.begin(), a.begin() + N, x.begin());
    return x;
  };
  auto rhs_fn = [&sys, &cur, &rhs, &state_of](const Aug& a, Aug& d, double t) {
    ++rhs;
    const State x = state_of(a);
    State dx;
    std::array<double, N * N> J;
    if constexpr (detail::HasFlowWithJacobian<System>::value) {
      sys.FlowWithJacobian(cur, t, x, dx, J.data());
    } else {
      sys.Flow(cur, t, x, dx);
      sys.FlowJacobian(cur, t, x, J.data());
    }
    std::copy(dx.begin(), dx.end(), d.begin());
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < M; ++j) {
        double acc = 0.0;
        for (int k = 0; k < N; ++k) acc += J[i * N + k] * a[N + k * M + j];
        d[N + i * M + j] = acc;
      }
    }
    if constexpr (P > 0) {
      std::array<double, N * kNp> Fp;
      sys.FlowParamJacobian(cur, t, x, Fp.data());
      for (int i = 0; i < N; ++i)
        for (int j = 0; j < P; ++j) d[N + i * M + (M - P + j)] += Fp[i * kNp + j];
    }
  };

  using Base = odeint::runge_kutta_dopri5<Aug>;
  using Controlled = odeint::controlled_runge_kutta<Base, SensitivityErrorChecker<N>>;
  using Adjuster = typename Controlled::step_adjuster_type;
  odeint::dense_output_runge_kutta<Controlled> stepper(
      Controlled(SensitivityErrorChecker<N>(opt.atol, opt.rtol),
                 Adjuster(opt.max_step > 0.0 ? opt.max_step : 0.0), Base()));

  detail::GuardWatch<System> guards;  // the events of Simulate, on the same dense output
  auto finish = [&](Outcome o, int guard, double t, const Aug& a) {
    res.outcome = o;
    res.domain = cur;
    res.guard = guard;
    res.t = t;
    res.x = state_of(a);
    std::copy(a.begin() + N, a.end(), out.S.begin());
    res.rhs_evals = rhs;
    return out;
  };

  Aug a0;
  std::copy(x0.begin(), x0.end(), a0.begin());
  std::copy(S0.begin(), S0.end(), a0.begin() + N);
  if (!detail::AllFinite(x0) || !guards.Enter(sys, cur, t0, x0))
    return finish(Outcome::kNonFinite, -1, t0, a0);
  double dt = opt.initial_step;
  stepper.initialize(a0, t0, dt);
  Aug ae;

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
    const Aug& ab = stepper.current_state();
    const State xb = state_of(ab);
    if (!detail::AllFinite(xb)) return finish(Outcome::kNonFinite, -1, tb, ab);

    const auto c = guards.Scan(
        sys, cur, ta, tb, xb,
        [&](double t) {
          stepper.calc_state(t, ae);
          return state_of(ae);
        },
        opt);
    if (c.non_finite >= 0) return finish(Outcome::kNonFinite, c.non_finite, tb, ab);
    const int first = c.guard;
    const double t_first = c.t;

    if (first < 0) {
      obs.Step(cur, tb, xb);
      if (tb - t0 > opt.t_max) return finish(Outcome::kTimeLimit, -1, tb, ab);
      continue;
    }

    // Event: saltation correction (1)-(2), then the reset.
    stepper.calc_state(t_first, ae);
    State xe = state_of(ae);
    obs.Step(cur, t_first, xe);
    const int guard_domain = cur;
    std::array<double, N * M> S;
    std::copy(ae.begin() + N, ae.end(), S.begin());
    State fm, dg;
    sys.Flow(cur, t_first, xe, fm);
    const double dgdt = sys.GuardGradient(cur, first, t_first, xe, dg.data());
    double gdot = dgdt;
    for (int k = 0; k < N; ++k) gdot += dg[k] * fm[k];
    std::array<double, M> tau;
    for (int j = 0; j < M; ++j) {
      double acc = 0.0;
      for (int k = 0; k < N; ++k) acc += dg[k] * S[k * M + j];
      // A grazing crossing (gdot = 0) has no finite event-time derivative: NaN says so.
      tau[j] = -acc / gdot;
    }
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < M; ++j) S[i * M + j] += fm[i] * tau[j];
    std::array<double, N * N> R;
    sys.ResetJacobian(cur, first, t_first, xe, R.data());
    std::array<double, N * M> SR;
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < M; ++j) {
        double acc = 0.0;
        for (int k = 0; k < N; ++k) acc += R[i * N + k] * S[k * M + j];
        SR[i * M + j] = acc;
      }
    }
    const Jump jump = sys.OnGuard(cur, first, t_first, xe);
    ++res.events;
    std::copy(xe.begin(), xe.end(), ae.begin());
    if (jump.stops()) {
      std::copy(SR.begin(), SR.end(), ae.begin() + N);
      out.dt_end = tau;
      return finish(jump.outcome, first, t_first, ae);
    }
    cur = jump.next_domain;
    obs.Event(guard_domain, first, t_first, xe);
    State fp;
    sys.Flow(cur, t_first, xe, fp);
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < M; ++j) SR[i * M + j] -= fp[i] * tau[j];
    std::copy(SR.begin(), SR.end(), ae.begin() + N);
    if (res.events >= opt.max_events) return finish(Outcome::kStepLimit, first, t_first, ae);
    if (!detail::AllFinite(xe) || !guards.Enter(sys, cur, t_first, xe))
      return finish(Outcome::kNonFinite, -1, t_first, ae);
    dt =
        std::max(std::min(stepper.current_time_step(), opt.initial_step), 1e3 * opt.event_time_tol);
    stepper.initialize(ae, t_first, dt);
  }
}

}  // namespace hopstab::hybrid
