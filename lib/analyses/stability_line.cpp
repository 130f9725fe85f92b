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

// The solved points of one line a worker holds (positions it solved or looked ahead to).
struct StabilityLine : LineScratch {
  static constexpr char kTag = 0;
  const void* Tag() const override { return &kTag; }
  std::uint64_t line_start = std::numeric_limits<std::uint64_t>::max();
  std::map<std::uint64_t, SolvedPoint> solved;
};

StabilityLine& LineCache(GridLine& line) {
  LineScratch* sc = line.scratch.get();
  auto* c = sc && sc->Tag() == &StabilityLine::kTag ? static_cast<StabilityLine*>(sc) : nullptr;
  if (!c) {
    line.scratch = std::make_unique<StabilityLine>();
    c = static_cast<StabilityLine*>(line.scratch.get());
  }
  if (c->line_start != line.LineStart()) {
    c->solved.clear();
    c->line_start = line.LineStart();
  }
  return *c;
}

SolvedPoint SolveVia(GridLine& line, std::uint64_t k, const models::Vec* from,
                     const poincare::NewtonOptions& opt) {
  SolvedPoint r;
  const Status st = line.AtPosition(k, [&](const PointContext& c) {
    r = SolvePoint(c, from, opt);
    return r.status;
  });
  if (!st.ok()) r.status = st;
  return r;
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
  StabilityLine& cache = LineCache(line);
  if (auto it = cache.solved.find(k); it != cache.solved.end()) return it->second;
  // Without warm starts a point depends on nothing else; with them, on the block's prefix:
  // resume from the last position of this block the worker holds, else from the block start.
  std::uint64_t from = k;
  if (lo.warm) {
    const std::uint64_t block_start = k - k % lo.block;
    from = block_start;
    auto it = cache.solved.lower_bound(k);
    if (it != cache.solved.begin() && std::prev(it)->first >= block_start)
      from = std::prev(it)->first + 1;
  }
  for (std::uint64_t j = from; j <= k; ++j) {
    const SolvedPoint* prev = nullptr;
    if (lo.warm && j % lo.block != 0) {
      auto p = cache.solved.find(j - 1);
      if (p != cache.solved.end() && p->second.status.ok()) prev = &p->second;
    }
    SolvedPoint s = SolveVia(line, j, prev ? &prev->fp.s : nullptr, opt);
    cache.solved[j] = std::move(s);
  }
  // Keep what the next positions can use: this one (the next point's warm start) and any
  // look-ahead beyond it.
  cache.solved.erase(cache.solved.begin(), cache.solved.lower_bound(k));
  return cache.solved.at(k);
}

poincare::Boundary BoundaryToRight(const PointContext& ctx, const poincare::NewtonOptions& opt,
                                   const LineOptions& lo) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  poincare::Boundary none{kNaN, poincare::BoundaryType::kJump, {kNaN, kNaN}, 0};
  GridLine& line = *ctx.line;
  const std::uint64_t k = line.Position();
  if (k + 1 >= line.Length()) return none;
  // Copies: solving k + 1 may drop k from the cache (the cache keeps positions >= k + 1).
  const SolvedPoint a = SolveOnLine(ctx, k, opt, lo);
  const SolvedPoint& b = SolveOnLine(ctx, k + 1, opt, lo);
  const poincare::BoundarySample sa = a.Sample(), sb = b.Sample();
  if (!poincare::Crosses(sa, sb, lo.boundary)) return none;
  // Each solve inside the bracket starts from the last fixed point found (the bracket's left
  // end first): the sequence of solves is a function of the two neighbours only.
  models::Vec last = a.fp.s;
  auto solve = [&](double v) {
    SolvedPoint s;
    const Status st = line.AtValue(v, [&](const PointContext& c) {
      s = SolvePoint(c, &last, opt);
      return s.status;
    });
    if (!st.ok()) s.status = st;
    if (s.status.ok()) last = s.fp.s;
    return s.Sample();
  };
  return poincare::LocateBoundary(line.Value(k), sa, line.Value(k + 1), sb, solve, lo.boundary);
}

}  // namespace hopstab::analyses
