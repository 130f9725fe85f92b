// The hybrid engine against closed forms, and the event cases where other tools break.
#include "hybrid/engine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace hopstab::hybrid {
namespace {

// Ballistic flight y'' = -g from (y0, v0); guard: y falls through `h` -> stop.
struct Ballistic {
  static constexpr int kDim = 2;
  using State = std::array<double, 2>;
  double g = 9.81, h = 0.0;
  void Flow(int, double, const State& x, State& d) const {
    d[0] = x[1];
    d[1] = -g;
  }
  int NumGuards(int) const { return 1; }
  GuardDirection Direction(int, int) const { return GuardDirection::kFalling; }
  double GuardValue(int, int, double, const State& x) const { return x[0] - h; }
  Jump OnGuard(int, int, double, State&) const { return Jump::Stop(Outcome::kSectionReached); }
};

TEST(Engine, BallisticTouchdownMatchesClosedForm) {
  Ballistic b;
  b.h = 0.3;
  IntegratorOptions o;
  o.rtol = o.atol = 1e-10;
  const double y0 = 1.2, v0 = 0.7;
  auto r = Simulate(b, 0, 0.0, {y0, v0}, o);
  ASSERT_EQ(r.outcome, Outcome::kSectionReached);
  // y0 + v0 t - g t^2 / 2 = h  ->  t = (v0 + sqrt(v0^2 + 2 g (y0 - h))) / g
  const double t = (v0 + std::sqrt(v0 * v0 + 2 * b.g * (y0 - b.h))) / b.g;
  EXPECT_NEAR(r.t, t, 1e-12);
  EXPECT_NEAR(r.x[0], b.h, 1e-12);
  EXPECT_NEAR(r.x[1], v0 - b.g * t, 1e-10);
}

// Harmonic oscillator x'' = -w^2 x from (1, 0): x crosses zero falling at t = pi / (2 w).
struct Oscillator {
  static constexpr int kDim = 2;
  using State = std::array<double, 2>;
  double w = 3.0;
  void Flow(int, double, const State& x, State& d) const {
    d[0] = x[1];
    d[1] = -w * w * x[0];
  }
  int NumGuards(int) const { return 1; }
  GuardDirection Direction(int, int) const { return GuardDirection::kFalling; }
  double GuardValue(int, int, double, const State& x) const { return x[0]; }
  Jump OnGuard(int, int, double, State&) const { return Jump::Stop(Outcome::kSectionReached); }
};

TEST(Engine, OscillatorCrossingConvergesWithTolerance) {
  Oscillator s;
  const double exact = M_PI / (2 * s.w);
  double prev_err = 1.0;
  for (double tol : {1e-4, 1e-6, 1e-8, 1e-10, 1e-12}) {
    IntegratorOptions o;
    o.rtol = o.atol = tol;
    auto r = Simulate(s, 0, 0.0, {1.0, 0.0}, o);
    ASSERT_EQ(r.outcome, Outcome::kSectionReached);
    const double err = std::fabs(r.t - exact);
    // The event time error follows the integration error: it must shrink with the tolerance
    // and stay within a small multiple of it.
    EXPECT_LT(err, 50 * tol) << "tol " << tol;
    EXPECT_LE(err, prev_err * 1.01 + 1e-15) << "tol " << tol;
    EXPECT_NEAR(r.x[1], -s.w, 100 * tol);  // velocity -w sin(pi/2)
    prev_err = err;
  }
}

// A bouncing ball (restitution 1): the guard is zero right after each reset and must not
// fire again at once; bounce times are known in closed form.
struct Bouncer {
  static constexpr int kDim = 2;
  using State = std::array<double, 2>;
  double g = 9.81;
  int bounces_to_stop = 3;
  mutable int bounces = 0;
  void Flow(int, double, const State& x, State& d) const {
    d[0] = x[1];
    d[1] = -g;
  }
  int NumGuards(int) const { return 1; }
  GuardDirection Direction(int, int) const { return GuardDirection::kFalling; }
  double GuardValue(int, int, double, const State& x) const { return x[0]; }
  Jump OnGuard(int, int, double, State& x) const {
    x[0] = 0.0;  // exactly on the guard after the reset
    x[1] = -x[1];
    return ++bounces == bounces_to_stop ? Jump::Stop(Outcome::kSectionReached) : Jump::Continue(0);
  }
};

struct EventLog {
  std::vector<double> times;
  template <class S>
  void Step(int, double, const S&) {}
  template <class S>
  void Event(int, int, double t, const S&) {
    times.push_back(t);
  }
};

TEST(Engine, GuardZeroAfterResetDoesNotRefire) {
  Bouncer b;
  IntegratorOptions o;
  o.rtol = o.atol = 1e-11;
  EventLog log;
  const double y0 = 1.0;
  auto r = Simulate(b, 0, 0.0, {y0, 0.0}, o, log);
  ASSERT_EQ(r.outcome, Outcome::kSectionReached);
  ASSERT_EQ(log.times.size(), 2u);  // the third bounce stopped
  const double t1 = std::sqrt(2 * y0 / b.g), period = 2 * t1;
  EXPECT_NEAR(log.times[0], t1, 1e-9);
  EXPECT_NEAR(log.times[1], t1 + period, 1e-9);
  EXPECT_NEAR(r.t, t1 + 2 * period, 1e-9);
  EXPECT_EQ(r.events, 3);
}

// x' = 1 with guards t - 0.30 and t - 0.35 (rising): with a huge step both cross inside one
// step; both must be found, in order.
struct TwoGuards {
  static constexpr int kDim = 1;
  using State = std::array<double, 1>;
  void Flow(int, double, const State&, State& d) const { d[0] = 1.0; }
  int NumGuards(int) const { return 2; }
  GuardDirection Direction(int, int) const { return GuardDirection::kRising; }
  double GuardValue(int, int g, double, const State& x) const {
    return x[0] - (g == 0 ? 0.30 : 0.35);
  }
  Jump OnGuard(int, int g, double, State&) const {
    return g == 0 ? Jump::Continue(0) : Jump::Stop(Outcome::kSectionReached);
  }
};

TEST(Engine, TwoCrossingsInOneStepFoundInOrder) {
  TwoGuards s;
  IntegratorOptions o;
  o.initial_step = 1.0;  // the first step spans both crossings
  EventLog log;
  auto r = Simulate(s, 0, 0.0, {0.0}, o, log);
  ASSERT_EQ(r.outcome, Outcome::kSectionReached);
  ASSERT_EQ(log.times.size(), 1u);
  EXPECT_NEAR(log.times[0], 0.30, 1e-12);
  EXPECT_EQ(r.guard, 1);
  EXPECT_NEAR(r.t, 0.35, 1e-12);
}

// A guard that touches zero without crossing: g = -(t - 1)^2 must not fire; a second guard
// ends the run at t = 2.
struct Touch {
  static constexpr int kDim = 1;
  using State = std::array<double, 1>;
  void Flow(int, double, const State&, State& d) const { d[0] = 1.0; }
  int NumGuards(int) const { return 2; }
  GuardDirection Direction(int, int) const { return GuardDirection::kRising; }
  double GuardValue(int, int g, double, const State& x) const {
    return g == 0 ? -(x[0] - 1.0) * (x[0] - 1.0) : x[0] - 2.0;
  }
  Jump OnGuard(int, int g, double, State&) const {
    return Jump::Stop(g == 0 ? Outcome::kFell : Outcome::kSectionReached);
  }
};

TEST(Engine, TouchingGuardDoesNotFire) {
  Touch s;
  IntegratorOptions o;
  o.max_step = 0.1;
  auto r = Simulate(s, 0, 0.0, {0.0}, o);
  EXPECT_EQ(r.outcome, Outcome::kSectionReached);
  EXPECT_EQ(r.guard, 1);
  EXPECT_NEAR(r.t, 2.0, 1e-12);
}

// A guard returning NaN ends the run with kNonFinite (no hang, no crash).
struct NanGuard {
  static constexpr int kDim = 1;
  using State = std::array<double, 1>;
  void Flow(int, double, const State&, State& d) const { d[0] = 1.0; }
  int NumGuards(int) const { return 1; }
  GuardDirection Direction(int, int) const { return GuardDirection::kRising; }
  double GuardValue(int, int, double, const State& x) const {
    return x[0] < 0.5 ? x[0] - 1 : std::nan("");
  }
  Jump OnGuard(int, int, double, State&) const { return Jump::Stop(Outcome::kSectionReached); }
};

TEST(Engine, NanGuardIsAFailureNotAHang) {
  NanGuard s;
  IntegratorOptions o;
  o.max_step = 0.05;
  auto r = Simulate(s, 0, 0.0, {0.0}, o);
  EXPECT_EQ(r.outcome, Outcome::kNonFinite);
  EXPECT_LT(r.t, 0.6);
}

// A flow that blows up (x' = x^2 from 1, finite-time singularity at t = 1) -> kNonFinite or a
// cap, never a hang.
struct BlowUp {
  static constexpr int kDim = 1;
  using State = std::array<double, 1>;
  void Flow(int, double, const State& x, State& d) const { d[0] = x[0] * x[0]; }
  int NumGuards(int) const { return 0; }
  GuardDirection Direction(int, int) const { return GuardDirection::kRising; }
  double GuardValue(int, int, double, const State&) const { return 0; }
  Jump OnGuard(int, int, double, State&) const { return Jump::Stop(Outcome::kOk); }
};

TEST(Engine, BlowUpEndsWithAReason) {
  BlowUp s;
  IntegratorOptions o;
  o.max_steps = 5000;
  auto r = Simulate(s, 0, 0.0, {1.0}, o);
  EXPECT_TRUE(r.outcome == Outcome::kNonFinite || r.outcome == Outcome::kStepLimit ||
              r.outcome == Outcome::kTimeLimit)
      << OutcomeName(r.outcome);
}

}  // namespace
}  // namespace hopstab::hybrid

namespace hopstab::hybrid {
namespace {
// A guard that is zero at the start and leaves and re-crosses within the very first step
// (ball thrown up from the ground with a 1 s first step): found by sampling the dense output.
TEST(Engine, GuardLeavingZeroAndRecrossingInOneStepIsFound) {
  Ballistic b;
  b.h = 0.0;
  IntegratorOptions o;
  o.initial_step = 1.0;  // the polynomial flow is integrated exactly: the step is accepted
  const double v0 = 1.0;
  auto r = Simulate(b, 0, 0.0, {0.0, v0}, o);
  ASSERT_EQ(r.outcome, Outcome::kSectionReached);
  EXPECT_EQ(r.steps, 1);
  EXPECT_NEAR(r.t, 2 * v0 / b.g, 1e-12);
}
// Ballistic fall with `n0` guards in domain 0 and `n1` in domain 1: guard k of a domain is
// y - h_k with h_k = 1 - 0.05 (k + 1) (falling), so in a fall from y = 1.2 guard 0 fires
// first; domain 0's guard 0 resets into domain 1, where the last guard (lowest) stops.
struct ManyGuards {
  static constexpr int kDim = 2;
  using State = std::array<double, 2>;
  int n0 = 1, n1 = 1;
  void Flow(int, double, const State& x, State& d) const {
    d[0] = x[1];
    d[1] = -9.81;
  }
  int NumGuards(int domain) const { return domain == 0 ? n0 : n1; }
  GuardDirection Direction(int, int) const { return GuardDirection::kFalling; }
  double GuardValue(int domain, int g, double, const State& x) const {
    // In domain 1 only the last guard is live (the others sit far below the floor).
    if (domain == 1 && g != n1 - 1) return x[0] + 100.0;
    return x[0] - (1.0 - 0.05 * (g + 1));
  }
  Jump OnGuard(int domain, int, double, State&) const {
    return domain == 0 ? Jump::Continue(1) : Jump::Stop(Outcome::kSectionReached);
  }
};

TEST(Engine, GuardCountAtTheBufferLimitWorks) {
  ManyGuards s;
  s.n0 = 1;
  s.n1 = kMaxGuards;  // every buffer slot in use; the last slot's guard ends the fall
  auto r = Simulate(s, 0, 0.0, {1.2, 0.0}, IntegratorOptions{});
  ASSERT_EQ(r.outcome, Outcome::kSectionReached);
  EXPECT_EQ(r.guard, kMaxGuards - 1);
  EXPECT_NEAR(r.x[0], 1.0 - 0.05 * kMaxGuards, 1e-9);  // y = h of the last guard
}

TEST(Engine, MoreGuardsThanTheBuffersHoldAreRefused) {
  ManyGuards s;
  s.n0 = kMaxGuards + 1;  // refused on entry, before any buffer is touched
  try {
    Simulate(s, 0, 0.0, {1.2, 0.0}, IntegratorOptions{});
    FAIL() << "a domain with " << s.n0 << " guards was accepted";
  } catch (const std::length_error& e) {
    EXPECT_NE(std::string(e.what()).find("domain 0 declares 17 guards"), std::string::npos)
        << e.what();
  }
  // A domain entered later (after a reset) is checked when it is entered.
  s.n0 = 1;
  s.n1 = kMaxGuards + 1;
  EXPECT_THROW(Simulate(s, 0, 0.0, {1.2, 0.0}, IntegratorOptions{}), std::length_error);
  s.n1 = -1;
  EXPECT_THROW(Simulate(s, 0, 0.0, {1.2, 0.0}, IntegratorOptions{}), std::length_error);
}

// A system that declares its guard count at compile time is checked by a static_assert
// (a count above kMaxGuards does not compile); the trait that finds the declaration:
struct DeclaresCount : ManyGuards {
  static constexpr int kGuardCount = 2;
};
static_assert(detail::HasGuardCount<DeclaresCount>::value);
static_assert(!detail::HasGuardCount<ManyGuards>::value);

TEST(Engine, DeclaredGuardCountWithinTheBuffersRuns) {
  DeclaresCount s;
  s.n0 = 1;
  s.n1 = 2;
  auto r = Simulate(s, 0, 0.0, {1.2, 0.0}, IntegratorOptions{});
  ASSERT_EQ(r.outcome, Outcome::kSectionReached);
  EXPECT_NEAR(r.x[0], 0.9, 1e-9);
}

}  // namespace
}  // namespace hopstab::hybrid
