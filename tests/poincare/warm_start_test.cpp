// The warm-start rule of the stability analysis (analyses/stability_line.hpp) on a grid line
// of logistic maps x -> r x (1 - x) (fixed point 1 - 1/r, F' = 2 - r; Strogatz sec. 10.3),
// r = 2.25 + 0.1 k at position k: a point's result is the same bits whichever order, or
// whichever worker's cache, computes it; Newton starts where the rule says; a failed warm
// start falls back to the guess; the boundary at r = 3 is found through the line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "analyses/stability_line.hpp"

namespace hopstab::analyses {
namespace {

class Logistic : public models::Model {
 public:
  explicit Logistic(double r) : r_(r) {
    info_.name = "logistic";
    info_.state = {{"x", "1", "x"}};
  }
  const models::ModelInfo& Info() const override { return info_; }
  models::Vec NominalInput() const override { return models::Vec(0); }
  models::MapResult Map(const models::Vec& s, const models::Vec&,
                        models::Trajectory* = nullptr) const override {
    models::MapResult m;
    // Outside (0, 0.95) the "hop" fails, as a real model's step can (a warm start from there
    // cannot converge).
    if (!(s[0] > 0 && s[0] < 0.95)) {
      m.status = Status::Fail(Outcome::kNonFinite, "outside the domain");
      return m;
    }
    m.status = Status::Ok();
    m.next = models::Vec::Constant(1, r_ * s[0] * (1 - s[0]));
    return m;
  }

 private:
  double r_;
  models::ModelInfo info_;
};

double R(std::uint64_t k) { return 2.25 + 0.1 * double(k); }  // 3 between k = 7 and 8

// A grid of `rows` lines of ten points: r = R(j) + 0.3 row at position j of line `row`, the
// row being the cross axis' value. AtIndex builds the point's model and [analysis] values
// afresh, as the job's evaluator does.
class Line : public GridLine {
 public:
  std::uint64_t k = 0, row = 0, rows = 1;
  int solves = 0;
  double Rate(std::uint64_t j) const { return R(j) + 0.3 * double(row); }
  std::uint64_t LineStart() const override { return 100 + 10 * row; }
  std::uint64_t Position() const override { return k; }
  std::uint64_t Length() const override { return 10; }
  double Value(std::uint64_t j) const override { return R(j); }
  Status AtIndex(std::uint64_t i, const PointFn& f) override {
    return At(R((i - 100) % 10) + 0.3 * double((i - 100) / 10), f);
  }
  Status AtValue(double v, const PointFn& f) override { return At(v + 0.3 * double(row), f); }
  bool HasCrossNeighbour() const override { return row + 1 < rows; }
  double CrossValue(int d) const override { return double(row) + d; }
  Status AtCrossValue(double v, const PointFn& f) override { return At(R(k) + 0.3 * v, f); }

 private:
  Status At(double r, const PointFn& f) {
    ++solves;
    Logistic m(r);
    ParamSet p;
    p.Set("x", 0.55);  // the job's guess
    p.Set("pin", 0);
    PointContext c{m, p, 0, 0};
    c.line = this;
    return f(c);
  }
};

LineOptions Warm(std::uint64_t block) {
  LineOptions o;
  o.warm = true;
  o.block = block;
  return o;
}

// Calls f with the context of position k of `line` as the point being evaluated.
template <class F>
auto AtPoint(Line& line, std::uint64_t k, F f) {
  line.k = k;
  Logistic m(line.Rate(k));
  ParamSet p;
  p.Set("x", 0.55);
  p.Set("pin", 0);
  PointContext c{m, p, line.LineStart() + k, 0};
  c.line = &line;
  return f(c);
}

// Solves position k of `line` (as the analysis does for the point being evaluated).
SolvedPoint At(Line& line, std::uint64_t k, const LineOptions& lo) {
  return AtPoint(line, k, [&](const PointContext& c) {
    return SolveOnLine(c, k, poincare::NewtonOptions{}, lo);
  });
}

// The boundary from position k of `line` to the same position of the next line.
poincare::Boundary Across(Line& line, std::uint64_t k, const LineOptions& lo) {
  const SolvedPoint own = At(line, k, lo);
  return AtPoint(line, k, [&](const PointContext& c) {
    return BoundaryAcross(c, own, poincare::NewtonOptions{}, lo);
  });
}

// The same to the right neighbour.
poincare::Boundary Right(Line& line, std::uint64_t k, const LineOptions& lo) {
  const SolvedPoint own = At(line, k, lo);
  return AtPoint(line, k, [&](const PointContext& c) {
    return BoundaryToRight(c, own, poincare::NewtonOptions{}, lo);
  });
}

std::uint64_t Bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, 8);
  return b;
}

TEST(WarmStart, SameBitsInAnyOrderAndCache) {
  const LineOptions lo = Warm(4);
  Line forward;
  std::vector<SolvedPoint> ref;
  for (std::uint64_t k = 0; k < 10; ++k) ref.push_back(At(forward, k, lo));
  for (std::uint64_t k = 0; k < 10; ++k) {
    ASSERT_TRUE(ref[k].status.ok()) << k;
    EXPECT_NEAR(ref[k].fp.s[0], 1 - 1 / R(k), 1e-9) << k;
    // Where Newton started: the guess at each block start, else the neighbour.
    EXPECT_EQ(ref[k].start, k % 4 == 0 ? NewtonStart::kGuess : NewtonStart::kNeighbour) << k;
    // Alone (a fresh worker: a chunk, shard or resume starting here) ...
    Line fresh;
    const SolvedPoint one = At(fresh, k, lo);
    EXPECT_EQ(Bits(one.fp.s[0]), Bits(ref[k].fp.s[0])) << k;
    EXPECT_EQ(one.fp.iterations, ref[k].fp.iterations) << k;
    EXPECT_EQ(Bits(one.spectrum.lambda_max), Bits(ref[k].spectrum.lambda_max)) << k;
    // ... it solved its block's prefix itself: k % 4 + 1 points.
    EXPECT_EQ(fresh.solves, int(k % 4 + 1)) << k;
  }
  // Backwards through one worker's cache.
  Line backward;
  for (std::uint64_t k = 10; k-- > 0;)
    EXPECT_EQ(Bits(At(backward, k, lo).fp.s[0]), Bits(ref[k].fp.s[0])) << k;
  // Warm starts need fewer iterations than the guess here (the fixed point moves with r).
  int warm = 0, cold = 0;
  for (std::uint64_t k = 0; k < 10; ++k) {
    Line c;
    warm += ref[k].fp.iterations;
    cold += At(c, k, LineOptions{}).fp.iterations;
  }
  EXPECT_LT(warm, cold);
}

TEST(WarmStart, FailedWarmStartFallsBackToTheGuess) {
  Logistic m(2.5);
  ParamSet p;
  p.Set("x", 0.55);
  p.Set("pin", 0);
  const PointContext c{m, p, 0, 0};
  const models::Vec bad = models::Vec::Constant(1, 0.97);  // outside the map's domain
  const SolvedPoint fb = SolvePoint(c, &bad, poincare::NewtonOptions{});
  const SolvedPoint guess = SolvePoint(c, nullptr, poincare::NewtonOptions{});
  ASSERT_TRUE(fb.status.ok());
  EXPECT_EQ(fb.start, NewtonStart::kGuessAfterNeighbour);
  EXPECT_EQ(Bits(fb.fp.s[0]), Bits(guess.fp.s[0]));
  EXPECT_NEAR(fb.fp.s[0], 0.6, 1e-12);
}

TEST(WarmStart, BoundaryThroughTheLineIsThePeriodDoublingAtThree) {
  LineOptions lo = Warm(4);
  lo.boundaries = true;
  Line line;
  const poincare::Boundary b = Right(line, 7, lo);  // r = 2.95; its right neighbour 3.05
  EXPECT_NEAR(b.value, 3.0, 1e-7);
  EXPECT_NEAR(b.offset, 0.5, 1e-6);
  EXPECT_EQ(b.type, poincare::BoundaryType::kPeriodDoubling);
  EXPECT_NEAR(b.critical.real(), -1.0, 1e-6);
  // No crossing between 6 and 7 (both stable), none past the line's end.
  EXPECT_TRUE(std::isnan(Right(line, 6, lo).value));
  EXPECT_TRUE(std::isnan(Right(line, 9, lo).value));
}

// The logistic map's period doubling at r = 3 (x* = 1 - 1/r, eigenvalue 2 - r) crossed along
// the cross axis: line 0 has r = 2.25 ... 3.15, line 1 0.3 more, so positions 5, 6, 7 (r =
// 2.75, 2.85, 2.95) cross it at row (3 - R(k)) / 0.3. The next line's points, solved as the
// look-ahead, are that line's own: a fresh worker on line 1 finds the same bits, and the
// worker that looked ahead solves nothing again when it gets there.
TEST(WarmStart, BoundaryAcrossLinesIsThePeriodDoublingAtThree) {
  LineOptions lo = Warm(4);
  lo.boundaries = lo.cross = true;
  Line line;
  line.rows = 2;
  for (std::uint64_t k = 0; k < 10; ++k) {
    const poincare::Boundary b = Across(line, k, lo);
    if (k >= 5 && k <= 7) {
      EXPECT_NEAR(b.value, (3.0 - R(k)) / 0.3, 1e-6) << k;
      EXPECT_NEAR(b.offset, b.value, 1e-12) << k;  // rows 0 to 1: the offset is the row
      EXPECT_EQ(b.type, poincare::BoundaryType::kPeriodDoubling) << k;
      EXPECT_NEAR(b.critical.real(), -1.0, 1e-6) << k;
      EXPECT_GT(b.evals, 0) << k;
    } else {
      EXPECT_TRUE(std::isnan(b.value)) << k << " " << b.value;
    }
  }
  line.row = 1;
  const int before = line.solves;
  Line fresh;
  fresh.row = 1;
  fresh.rows = 2;
  for (std::uint64_t k = 0; k < 10; ++k) {
    const SolvedPoint a = At(line, k, lo), b = At(fresh, k, lo);
    ASSERT_TRUE(a.status.ok()) << k;
    EXPECT_NEAR(a.fp.s[0], 1 - 1 / line.Rate(k), 1e-9) << k;
    EXPECT_EQ(Bits(a.fp.s[0]), Bits(b.fp.s[0])) << k;
    EXPECT_EQ(Bits(a.spectrum.lambda_max), Bits(b.spectrum.lambda_max)) << k;
    EXPECT_EQ(a.start, b.start) << k;
  }
  EXPECT_EQ(line.solves, before);
  // The last line has no neighbour across.
  EXPECT_TRUE(std::isnan(Across(line, 6, lo).value));
}

}  // namespace
}  // namespace hopstab::analyses
