// The stability-boundary locator (poincare/boundary.hpp) through the same fixed-point solver
// the stability analysis uses, on maps whose boundaries are known in closed form:
//   period doubling: the logistic map x -> r x (1 - x), fixed point 1 - 1/r, F' = 2 - r,
//     through -1 at r = 3 (Strogatz, Nonlinear Dynamics and Chaos, sec. 10.3);
//   fold (+1): x -> p + (1 + r)(x - p) with p = 0.3 + sin r: the moving fixed point x = p,
//     F' = 1 + r, through +1 at r = 0. (Linear in x - p so Newton finds p exactly: at a
//     generic fold J - I is singular and the fixed point itself is ill-conditioned, e.g. a
//     pitchfork's cubic gives x only to tol^(1/3), and that is not what this tests.)
//   Neimark-Sacker: z -> c + (1 + r) R(theta) (z - c) + |z - c|^2 (z - c) in the plane,
//     eigenvalues (1 + r) e^{+-i theta}, through the unit circle at r = 0.
#include "poincare/boundary.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"

namespace hopstab::poincare {
namespace {

enum class Kind { kLogistic, kPitchfork, kRotation };
constexpr double kTheta = 1.0;

class TestMap : public models::Model {
 public:
  TestMap(Kind kind, double r) : kind_(kind), r_(r) {
    info_.name = "test_map";
    info_.state = {{"x", "1", "x"}};
    if (kind == Kind::kRotation) info_.state.push_back({"y", "1", "y"});
  }
  const models::ModelInfo& Info() const override { return info_; }
  models::Vec NominalInput() const override { return models::Vec(0); }
  models::MapResult Map(const models::Vec& s, const models::Vec&,
                        models::Trajectory* = nullptr) const override {
    models::MapResult m;
    m.status = Status::Ok();
    m.next = s;
    if (kind_ == Kind::kLogistic) {
      m.next[0] = r_ * s[0] * (1 - s[0]);
    } else if (kind_ == Kind::kPitchfork) {
      const double p = 0.3 + std::sin(r_), d = s[0] - p;
      m.next[0] = p + (1 + r_) * d;
    } else {
      const double cx = 0.2, cy = -0.4, dx = s[0] - cx, dy = s[1] - cy;
      const double q = dx * dx + dy * dy, a = 1 + r_;
      m.next[0] = cx + a * (std::cos(kTheta) * dx - std::sin(kTheta) * dy) + q * dx;
      m.next[1] = cy + a * (std::sin(kTheta) * dx + std::cos(kTheta) * dy) + q * dy;
    }
    return m;
  }

 private:
  Kind kind_;
  double r_;
  models::ModelInfo info_;
};

// The solver as the stability analysis runs it: Newton from the last fixed point, Jacobian,
// effective spectrum (no neutral directions here).
struct Solver {
  Kind kind;
  models::Vec last;
  int solves = 0;
  BoundarySample operator()(double r) {
    ++solves;
    TestMap m(kind, r);
    NewtonOptions opt;
    FixedPointResult fp = FindFixedPoint(m, last, m.NominalInput(), {}, opt);
    BoundarySample s;
    if (!fp.status.ok()) return s;
    JacobianResult jr = MapJacobian(m, fp.s, m.NominalInput(), opt.fd_step, false, opt.jacobian);
    if (!jr.status.ok()) return s;
    Spectrum sp = ComputeSpectrum(jr.A, {});
    last = fp.s;
    s.ok = true;
    s.g = sp.lambda_max - 1;
    s.critical = sp.effective[0];
    return s;
  }
};

Boundary Locate(Kind kind, models::Vec start, double ra, double rb, int* solves = nullptr) {
  Solver solve{kind, start};
  const BoundarySample a = solve(ra);
  const models::Vec left = solve.last;
  const BoundarySample b = solve(rb);
  solve.last = left;  // the analysis starts inside the bracket from its left end
  solve.solves = 0;
  BoundaryOptions opt;
  opt.tol = 1e-9;
  EXPECT_TRUE(Crosses(a, b, opt));
  Boundary r = LocateBoundary(
      ra, a, rb, b, [&](double v) { return solve(v); }, opt);
  if (solves) *solves = solve.solves;
  EXPECT_EQ(r.evals, solve.solves);
  return r;
}

TEST(Boundary, LogisticMapPeriodDoublingAtThree) {
  int solves = 0;
  // Brackets placed unevenly so the answer is not a bisection midpoint.
  const Boundary b = Locate(Kind::kLogistic, models::Vec::Constant(1, 0.6), 2.83, 3.07, &solves);
  EXPECT_NEAR(b.value, 3.0, 1e-7);
  EXPECT_EQ(b.type, BoundaryType::kPeriodDoubling);
  EXPECT_NEAR(b.critical.real(), -1.0, 1e-6);
  EXPECT_NEAR(b.critical.imag(), 0.0, 1e-12);
  // Superlinear: far fewer solves than the ~28 halvings to 1e-9 of the bracket.
  EXPECT_LT(solves, 20);
  // The other way round (unstable end first) gives the same crossing.
  const Boundary c = Locate(Kind::kLogistic, models::Vec::Constant(1, 0.7), 3.2, 2.9);
  EXPECT_NEAR(c.value, 3.0, 1e-7);
  EXPECT_EQ(c.type, BoundaryType::kPeriodDoubling);
}

TEST(Boundary, RealEigenvalueThroughPlusOneIsAFold) {
  const Boundary b = Locate(Kind::kPitchfork, models::Vec::Constant(1, 0.2), -0.11, 0.05);
  EXPECT_NEAR(b.value, 0.0, 1e-7);
  EXPECT_EQ(b.type, BoundaryType::kFold);
  EXPECT_NEAR(b.critical.real(), 1.0, 1e-6);
}

TEST(Boundary, RotationIsNeimarkSacker) {
  models::Vec s0(2);
  s0 << 0.25, -0.35;
  const Boundary b = Locate(Kind::kRotation, s0, -0.07, 0.13);
  EXPECT_NEAR(b.value, 0.0, 1e-7);
  EXPECT_EQ(b.type, BoundaryType::kNeimarkSacker);
  EXPECT_NEAR(std::abs(b.critical), 1.0, 1e-6);
  EXPECT_NEAR(std::abs(std::arg(b.critical)), kTheta, 1e-6);
}

TEST(Boundary, NoCrossingWithoutASignChangeBeyondTheMargin) {
  BoundaryOptions opt;
  BoundarySample a{true, -0.5, {0.5, 0}}, b{true, -0.1, {0.9, 0}};
  EXPECT_FALSE(Crosses(a, b, opt));
  b.g = 0.1;
  EXPECT_TRUE(Crosses(a, b, opt));
  a.g = -1e-9;  // lambda_max = 1 within noise: no boundary
  EXPECT_FALSE(Crosses(a, b, opt));
  a.g = -0.5;
  b.ok = false;  // a failed neighbour
  EXPECT_FALSE(Crosses(a, b, opt));
  const Boundary none = LocateBoundary(
      0, a, 1, b, [](double) { return BoundarySample{}; }, opt);
  EXPECT_TRUE(std::isnan(none.value));
}

// A solver that fails inside the bracket ends the search with a kJump, not a guessed type.
TEST(Boundary, SolverFailureInsideTheBracketIsAJump) {
  BoundaryOptions opt;
  const BoundarySample a{true, -0.2, {0.8, 0}}, b{true, 0.3, {-1.3, 0}};
  const Boundary r = LocateBoundary(
      1.0, a, 2.0, b, [](double) { return BoundarySample{}; }, opt);
  EXPECT_EQ(r.type, BoundaryType::kJump);
  EXPECT_GE(r.value, 1.0);
  EXPECT_LE(r.value, 2.0);
}

// A discontinuity (another branch) is located but typed kJump: lambda_max never reaches 1.
TEST(Boundary, DiscontinuityIsAJump) {
  BoundaryOptions opt;
  auto step = [](double v) {
    return BoundarySample{true, v < 1.37 ? -0.2 : 0.3, {v < 1.37 ? 0.8 : 1.3, 0}};
  };
  const Boundary r = LocateBoundary(1.0, step(1.0), 2.0, step(2.0), step, opt);
  EXPECT_EQ(r.type, BoundaryType::kJump);
  EXPECT_NEAR(r.value, 1.37, 1e-5);
}

}  // namespace
}  // namespace hopstab::poincare
