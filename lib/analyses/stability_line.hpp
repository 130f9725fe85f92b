// The stability analysis' per-point solve and what it carries along a grid line (issue 17):
// warm starts from the neighbour's fixed point in fixed blocks of the fastest axis, and the
// stability boundaries between a point and its right neighbour, and its neighbour on the next
// line along the cross axis.
//
// The rule that makes warm starts deterministic: position p of a line (GridLine) starts Newton
// from the job's guess when p % block == 0 or position p - 1 has no fixed point, else from
// the fixed point of position p - 1 as that point computed it by this same rule (the pinned
// components from p's own [analysis] values); when that Newton run fails, p starts again
// from the job's guess. A worker keeps
// the points it solved (LineScratch) and solves a missing prefix of the block itself, so a
// point's result does not depend on which worker, chunk, shard or run computes it.
#pragma once

#include <cstdint>
#include <map>

#include "analyses/analysis.hpp"
#include "poincare/boundary.hpp"
#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"

namespace hopstab::analyses {

// Where a point's Newton run started (the field newton_start).
enum class NewtonStart : int { kGuess = 0, kNeighbour = 1, kGuessAfterNeighbour = 2 };

struct SolvedPoint {
  Status status;  // ok when the fixed point, its Jacobian and spectrum are valid
  poincare::FixedPointResult fp;
  std::vector<int> pinned;
  models::Mat J;
  poincare::Spectrum spectrum;
  NewtonStart start = NewtonStart::kGuess;
  poincare::BoundarySample Sample() const;
};

// The fixed point (from `from`'s free components when not null, falling back to the job's
// guess when that Newton run fails), its Jacobian and spectrum, at the point `ctx` (whose
// [analysis] values give the guess, the pinned components and `pin`).
SolvedPoint SolvePoint(const PointContext& ctx, const models::Vec* from,
                       const poincare::NewtonOptions& opt);

struct LineOptions {
  bool warm = false;         // warm_start = neighbour
  std::uint64_t block = 16;  // warm_block
  bool boundaries = false;   // boundaries >= 1: along the fastest axis
  bool cross = false;        // boundaries = 2: also along the cross (second-fastest) axis
  poincare::BoundaryOptions boundary;
};

// The solved point at position k of ctx's line, by the rule above (cached per worker).
const SolvedPoint& SolveOnLine(const PointContext& ctx, std::uint64_t k,
                               const poincare::NewtonOptions& opt, const LineOptions& lo);

// The boundary between ctx's point, solved as `own` (SolveOnLine; a copy, not a reference
// into the cache, which solving the neighbours may drop), and its right neighbour (value NaN
// when none).
poincare::Boundary BoundaryToRight(const PointContext& ctx, const SolvedPoint& own,
                                   const poincare::NewtonOptions& opt, const LineOptions& lo);

// The same between ctx's point and its neighbour along the cross axis (the same position of
// the next line), that neighbour solved by the same rule as when its own line is evaluated.
poincare::Boundary BoundaryAcross(const PointContext& ctx, const SolvedPoint& own,
                                  const poincare::NewtonOptions& opt, const LineOptions& lo);

}  // namespace hopstab::analyses
