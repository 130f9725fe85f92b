#include "analyses/stability_line.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hopstab::analyses {
namespace {
// The [analysis] key `pin`: index 0 = the model's own choice, i + 1 = state component i.
std::vector<int> Pinned(const models::Model& m, double pin) {
  if (pin == 0.0) return m.DefaultPinned();
  return {int(pin) - 1};
}

// The solved points a worker holds, per line (by its start index): of the line it is on,
// and of the next line along the cross axis, which it looks ahead to for boundaries = 2 and
// usually reaches next (chunks of whole lines: PreferredChunkLines).
struct StabilityLine : LineScratch {
  static constexpr char kTag = 0;
  const void* Tag() const override { return &kTag; }
  std::map<std::uint64_t, std::map<std::uint64_t, SolvedPoint>> lines;
};

// The worker's cache, keeping only the lines this point may use: its own and the next one.
StabilityLine& LineCache(GridLine& line) {
  LineScratch* sc = line.scratch.get();
  auto* c = sc && sc->Tag() == &StabilityLine::kTag ? static_cast<StabilityLine*>(sc) : nullptr;
  if (!c) {
    line.scratch = std::make_unique<StabilityLine>();
    c = static_cast<StabilityLine*>(line.scratch.get());
  }
  const std::uint64_t own = line.LineStart(), next = own + line.Length();
  for (auto it = c->lines.begin(); it != c->lines.end();)
    it = it->first == own || it->first == next ? std::next(it) : c->lines.erase(it);
  return *c;
}

SolvedPoint SolveVia(GridLine& line, std::uint64_t index, const models::Vec* from,
                     const poincare::NewtonOptions& opt) {
  SolvedPoint r;
  const Status st = line.AtIndex(index, [&](const PointContext& c) {
    r = SolvePoint(c, from, opt);
    return r.status;
  });
  if (!st.ok()) r.status = st;
  return r;
}

// The solved point at position k of the line starting at `start`, by the rule of
// stability_line.hpp, from what `solved` (that line's cache) holds.
const SolvedPoint& SolveAt(GridLine& line, std::map<std::uint64_t, SolvedPoint>& solved,
                           std::uint64_t start, std::uint64_t k, const poincare::NewtonOptions& opt,
                           const LineOptions& lo) {
  if (auto it = solved.find(k); it != solved.end()) return it->second;
  // Without warm starts a point depends on nothing else; with them, on the block's prefix:
  // resume from the last position of this block the worker holds, else from the block start.
  std::uint64_t from = k;
  if (lo.warm) {
    const std::uint64_t block_start = k - k % lo.block;
    from = block_start;
    auto it = solved.lower_bound(k);
    if (it != solved.begin() && std::prev(it)->first >= block_start)
      from = std::prev(it)->first + 1;
  }
  for (std::uint64_t j = from; j <= k; ++j) {
    const SolvedPoint* prev = nullptr;
    if (lo.warm && j % lo.block != 0) {
      auto p = solved.find(j - 1);
      if (p != solved.end() && p->second.status.ok()) prev = &p->second;
    }
    solved[j] = SolveVia(line, start + j, prev ? &prev->fp.s : nullptr, opt);
  }
  return solved.at(k);
}

// Locates the crossing between solved points a and b, the parameter moved from va to vb by
// `at` (AtValue or AtCrossValue). Each solve inside the bracket starts from the last fixed
// point found (a's first): the sequence of solves is a function of the two neighbours only.
poincare::Boundary Locate(const SolvedPoint& a, const SolvedPoint& b, double va, double vb,
                          const std::function<Status(double, const GridLine::PointFn&)>& at,
                          const poincare::NewtonOptions& opt, const LineOptions& lo) {
  const poincare::BoundarySample sa = a.Sample(), sb = b.Sample();
  if (!poincare::Crosses(sa, sb, lo.boundary)) return {};
  models::Vec last = a.fp.s;
  auto solve = [&](double v) {
    SolvedPoint s;
    const Status st = at(v, [&](const PointContext& c) {
      s = SolvePoint(c, &last, opt);
      return s.status;
    });
    if (!st.ok()) s.status = st;
    if (s.status.ok()) last = s.fp.s;
    return s.Sample();
  };
  return poincare::LocateBoundary(va, sa, vb, sb, solve, lo.boundary);
}
}  // namespace

poincare::BoundarySample SolvedPoint::Sample() const {
  poincare::BoundarySample s;
  s.ok = status.ok() && spectrum.effective.size() > 0;
  if (s.ok) {
    s.g = spectrum.lambda_max - 1.0;
    s.critical = spectrum.effective[0];
  }
  return s;
}

SolvedPoint SolvePoint(const PointContext& ctx, const models::Vec* from,
                       const poincare::NewtonOptions& opt) {
  const models::Model& m = ctx.model;
  const models::Vec u = m.NominalInput();
  SolvedPoint r;
  r.pinned = Pinned(m, ctx.params.Get("pin"));
  const models::Vec guess = InitialState(m, ctx.params);
  if (from && from->size() == guess.size()) {
    // The neighbour's fixed point on the free components; the pinned ones are this point's
    // question (its [analysis] values), not the neighbour's.
    models::Vec s0 = *from;
    for (int i : r.pinned) s0[i] = guess[i];
    r.fp = poincare::FindFixedPoint(m, s0, u, r.pinned, opt);
    r.start = NewtonStart::kNeighbour;
    if (!r.fp.status.ok()) {
      r.fp = poincare::FindFixedPoint(m, guess, u, r.pinned, opt);
      r.start = NewtonStart::kGuessAfterNeighbour;
    }
  } else {
    r.fp = poincare::FindFixedPoint(m, guess, u, r.pinned, opt);
  }
  if (!r.fp.status.ok()) {
    r.status = r.fp.status;
    return r;
  }
  // Newton with exact Jacobians already has dF/ds at s* (same variational map); otherwise
  // central differences (or the exact map, if Newton did not need an iteration's Jacobian).
  if (r.fp.jacobian.size() > 0) {
    r.J = r.fp.jacobian;
  } else {
    poincare::JacobianResult jr =
        poincare::MapJacobian(m, r.fp.s, u, opt.fd_step, false, opt.jacobian);
    if (!jr.status.ok()) {
      r.status = jr.status;
      return r;
    }
    r.J = jr.A;
  }
  r.spectrum = poincare::ComputeSpectrum(r.J, m.NeutralLeftVectors(r.fp.s, u));
  r.status = Status::Ok();
  return r;
}

const SolvedPoint& SolveOnLine(const PointContext& ctx, std::uint64_t k,
                               const poincare::NewtonOptions& opt, const LineOptions& lo) {
  GridLine& line = *ctx.line;
  auto& solved = LineCache(line).lines[line.LineStart()];
  const SolvedPoint& r = SolveAt(line, solved, line.LineStart(), k, opt, lo);
  // Keep what the next positions can use: this one (the next point's warm start) and any
  // look-ahead beyond it.
  solved.erase(solved.begin(), solved.lower_bound(k));
  return r;
}

poincare::Boundary BoundaryToRight(const PointContext& ctx, const SolvedPoint& a,
                                   const poincare::NewtonOptions& opt, const LineOptions& lo) {
  GridLine& line = *ctx.line;
  const std::uint64_t k = line.Position();
  if (k + 1 >= line.Length()) return {};
  const SolvedPoint& b = SolveOnLine(ctx, k + 1, opt, lo);
  return Locate(
      a, b, line.Value(k), line.Value(k + 1),
      [&](double v, const GridLine::PointFn& f) { return line.AtValue(v, f); }, opt, lo);
}

poincare::Boundary BoundaryAcross(const PointContext& ctx, const SolvedPoint& a,
                                  const poincare::NewtonOptions& opt, const LineOptions& lo) {
  GridLine& line = *ctx.line;
  if (!line.HasCrossNeighbour()) return {};
  const std::uint64_t k = line.Position();
  // The next line's point by the same rule as when that line is evaluated: its cache keeps
  // the positions solved, for when the worker gets there; the latest kLookAheadPoints of them
  // on a long line (a worker whose chunk ends mid-line never gets there, and memory stays
  // bounded; a position dropped is solved again by the same rule if needed).
  constexpr size_t kLookAheadPoints = 4096;
  const std::uint64_t next = line.LineStart() + line.Length();
  auto& ahead = LineCache(line).lines[next];
  const SolvedPoint b = SolveAt(line, ahead, next, k, opt, lo);
  while (ahead.size() > kLookAheadPoints) ahead.erase(ahead.begin());
  return Locate(
      a, b, line.CrossValue(0), line.CrossValue(1),
      [&](double v, const GridLine::PointFn& f) { return line.AtCrossValue(v, f); }, opt, lo);
}

}  // namespace hopstab::analyses
