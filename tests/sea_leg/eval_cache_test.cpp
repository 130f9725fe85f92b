// The step-end evaluation reused by the guards and the observer (system.hpp, EvalCache): a
// guard evaluation that hits the cache gives exactly what a fresh evaluation gives, a changed
// state, time or domain is not served from it, and the held motor command (which the cached
// terms do not depend on) may change in between (a controller sample at the same instant).
#include <gtest/gtest.h>

#include <array>

#include "packages/sea_leg/model.hpp"
#include "packages/sea_leg/system.hpp"

namespace hopstab::sea_leg {
namespace {

State StanceState(const SeaLeg& leg) {
  ControllerParams c;
  State x = StartApex(leg, c, 0.0);  // foot on the ground, landing pose
  x[kGk] += 0.2;                     // knee spring loaded
  x[kGkd] = 0.5;
  x[kYd] = -0.3;
  x[kPhiK] = 1.0;
  return x;
}

std::array<double, 16> Guards(const SeaLegSystem& sys, int domain, double t, const State& x) {
  std::array<double, 16> v{};
  sys.GuardValues(domain, t, x, v.data());
  return v;
}

TEST(SeaLegEvalCache, CachedGuardValuesEqualFreshOnes) {
  SeaLegParams p;
  SeaLeg leg(p);
  const State x = StanceState(leg);
  for (int d : {int(kFlight), int(kStick), int(kSlipPos), int(kSlipNeg)}) {
    RunContext fresh_ctx, cached_ctx;
    fresh_ctx.sampling = cached_ctx.sampling = false;
    SeaLegSystem fresh(leg, &fresh_ctx), cached(leg, &cached_ctx);
    State dx;
    cached.Flow(d, 0.1, x, dx);  // fills the cache at (d, 0.1, x)
    ASSERT_TRUE(cached_ctx.last.Holds(d, 0.1, x));
    // a controller sample at the same instant changes the held command, not the terms
    cached_ctx.applied.phi = {0.3, 0.4};
    const auto a = Guards(cached, d, 0.1, x), b = Guards(fresh, d, 0.1, x);
    for (int g = 0; g < cached.NumGuards(d); ++g) EXPECT_EQ(a[g], b[g]) << "domain " << d;
  }
}

TEST(SeaLegEvalCache, AnotherStateTimeOrDomainIsNotServedFromTheCache) {
  SeaLegParams p;
  SeaLeg leg(p);
  const State x = StanceState(leg);
  State y = x;
  y[kGk] += 1e-9;
  RunContext ctx;
  ctx.sampling = false;
  SeaLegSystem sys(leg, &ctx);
  State dx;
  sys.Flow(kStick, 0.1, x, dx);
  EXPECT_FALSE(ctx.last.Holds(kStick, 0.1, y));
  EXPECT_FALSE(ctx.last.Holds(kStick, 0.2, x));
  EXPECT_FALSE(ctx.last.Holds(kSlipPos, 0.1, x));
  // and a guard evaluation at the other state gives that state's values
  RunContext ctx2;
  ctx2.sampling = false;
  SeaLegSystem other(leg, &ctx2);
  const auto a = Guards(sys, kStick, 0.1, y), b = Guards(other, kStick, 0.1, y);
  for (int g = 0; g < sys.NumGuards(kStick); ++g) EXPECT_EQ(a[g], b[g]);
}

}  // namespace
}  // namespace hopstab::sea_leg
