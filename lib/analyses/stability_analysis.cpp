#include "analyses/stability_analysis.hpp"

#include <algorithm>

#include "analyses/stability_line.hpp"
#include "common/errors.hpp"

namespace hopstab::analyses {
namespace {
LineOptions LineOptionsFrom(const ParamSet& p) {
  LineOptions o;
  o.warm = p.Get("warm_start") == 1.0;
  o.block = std::uint64_t(p.Get("warm_block"));
  o.boundaries = p.Get("boundaries") >= 1.0;
  o.cross = p.Get("boundaries") == 2.0;
  o.boundary = poincare::BoundaryOptions::FromParams(p);
  return o;
}

// Boundaries are located by moving the fastest axis (boundaries = 2: also the second-fastest)
// between its grid values: each must be a numeric [model] or [analysis] key of a cartesian
// grid.
void CheckGrid(const ParamSet& base, const FastAxis& fast, const std::string& file) {
  const double b = base.Get("boundaries");
  if (b == 0.0) return;
  auto not_numeric = [](const std::string& which, const std::string& key) {
    return which + " " + key +
           " is not a numeric [model] or [analysis] key (enumerated, integer or [integrator])";
  };
  std::string why;
  if (!fast.cartesian)
    why = "a zip or random grid has no grid lines";
  else if (fast.key.empty())
    why = "the grid has no axes";
  else if (!fast.numeric)
    why = not_numeric("the fastest axis", fast.key);
  else if (b == 2.0 && fast.cross_key.empty())
    why = "the grid has one axis";
  else if (b == 2.0 && !fast.cross_numeric)
    why = not_numeric("the second-fastest axis", fast.cross_key);
  if (!why.empty())
    throw ConfigError(file, "analysis.boundaries",
                      b == 1.0
                          ? "boundaries = 1 needs a cartesian grid whose last (fastest) axis is a "
                            "numeric model or analysis key: " +
                                why + "; put such an axis last or set boundaries = 0"
                          : "boundaries = 2 needs a cartesian grid whose last two axes are numeric "
                            "model or analysis keys: " +
                                why + "; put such axes last, or set boundaries = 1 or 0");
}

std::string Names(const models::Model& m, const std::vector<int>& idx) {
  std::string s;
  for (int i : idx) s += (s.empty() ? "" : ", ") + m.State()[size_t(i)].name;
  return s.empty() ? "none" : s;
}

// A pin is valid when the pinned components are transversal to the map's neutral
// directions: with one neutral left vector w (the gradient of a conserved quantity, or a
// neutral coordinate), holding s_i fixed and solving F(s) = s on the others determines the
// fixed point iff w_i != 0 (then F_i = s_i follows from the conserved quantity). w_i is a
// structural zero where it vanishes (tslip's w = e_y; slip's w = (g, xdot) at xdot = 0), so
// the test is exact. Throws ConfigError naming the components that qualify.
void CheckPin(const models::Model& probe, const ParamSet& base, const std::string& file) {
  const double pin = base.Get("pin");
  if (pin == 0.0) return;
  const size_t k = probe.DefaultPinned().size();
  const std::string chosen = probe.State()[size_t(pin) - 1].name;
  if (k != 1)
    throw ConfigError(file, "analysis.pin",
                      "pin = " + chosen + ": model " + probe.Name() + " has " + std::to_string(k) +
                          " neutral directions, its fixed points pin {" +
                          Names(probe, probe.DefaultPinned()) + "}; use pin = default");
  const models::Vec s0 = InitialState(probe, base);
  const std::vector<models::Vec> w = probe.NeutralLeftVectors(s0, probe.NominalInput());
  std::vector<int> ok;
  for (int i = 0; i < int(s0.size()); ++i)
    if (!w.empty() && w[0][i] != 0.0) ok.push_back(i);
  const int idx = int(pin) - 1;
  if (std::find(ok.begin(), ok.end(), idx) == ok.end())
    throw ConfigError(file, "analysis.pin",
                      "pin = " + chosen + " does not fix the neutral direction of model " +
                          probe.Name() + " at the [analysis] state; allowed: default, " +
                          Names(probe, ok));
}
// The fields of the boundaries along one axis: <prefix>offset, type, eig_re, eig_im, solves.
// `axis` names the axis, `x` its coordinate in the offset's formula.
void AddBoundaryFields(std::vector<FieldSpec>& fields, const std::string& prefix,
                       const std::string& axis, const std::string& x) {
  fields.push_back({prefix + "offset",
                    "1",
                    "stability boundary (lambda_max = 1) between this point and the next along " +
                        axis + ", as the fraction of the way there (" + x + " + offset d" + x +
                        "); NaN when lambda_max - 1 keeps its sign or either point failed",
                    {}});
  fields.push_back({prefix + "type",
                    "1",
                    "the boundary's type: 1 fold (eigenvalue +1), -1 period doubling (-1), 2 "
                    "Neimark-Sacker (complex pair), 0 a jump (no continuous crossing: another "
                    "branch, or the solver failed inside the bracket)",
                    {}});
  fields.push_back({prefix + "eig_re",
                    "1",
                    "the critical (largest effective) eigenvalue at the boundary, real part",
                    {}});
  fields.push_back({prefix + "eig_im", "1", "the critical eigenvalue, imaginary part", {}});
  fields.push_back({prefix + "solves", "1", "fixed-point solves spent locating the boundary", {}});
}

// A located boundary into the fields <prefix>offset, type, eig_re, eig_im (NaN when none)
// and solves.
void WriteBoundary(const poincare::Boundary& b, const std::string& prefix, const PointOutput& out) {
  if (!std::isnan(b.value)) {
    out[prefix + "offset"].Set(b.offset);
    out[prefix + "type"].Set(double(int(b.type)));
    out[prefix + "eig_re"].Set(b.critical.real());
    out[prefix + "eig_im"].Set(b.critical.imag());
  }
  out[prefix + "solves"].Set(b.evals);
}
}  // namespace

StabilityAnalysis::StabilityAnalysis(const models::Model& probe, const poincare::NewtonOptions& opt,
                                     const LineOptions& line)
    : opt_(opt), line_(line) {
  n_ = probe.State().size();
  n_eff_ = n_ - probe.DefaultPinned().size();
  std::vector<std::string> names;
  for (const models::Component& c : probe.State()) names.push_back(c.name);
  for (const models::Component& c : probe.State())
    fields_.push_back({"fp_" + c.name,
                       c.unit,
                       "fixed point: " + c.doc + " (where pinned = 1: the [analysis] value, held)",
                       {}});
  fields_.push_back({"newton_iterations", "1", "Newton iterations", {}});
  fields_.push_back({"residual", "1", "max |F(s*) - s*| at the fixed point", {}});
  fields_.push_back({"jacobian",
                     "1",
                     "return-map Jacobian dF/ds at s* (row i = dF_i/ds)",
                     {n_, n_},
                     {"jac_row", "jac_col"},
                     {names, names}});
  fields_.push_back(
      {"eig_re", "1", "all eigenvalues, real part (by decreasing modulus)", {n_}, {"eig"}});
  fields_.push_back({"eig_im", "1", "all eigenvalues, imaginary part", {n_}, {"eig"}});
  fields_.push_back(
      {"eig_eff_re", "1", "effective (non-neutral) eigenvalues, real part", {n_eff_}, {"eig_eff"}});
  fields_.push_back(
      {"eig_eff_im", "1", "effective eigenvalues, imaginary part", {n_eff_}, {"eig_eff"}});
  fields_.push_back({"lambda_max", "1", "largest |effective eigenvalue|", {}});
  fields_.push_back({"stable", "1", "1 if lambda_max < 1 - stability_margin, else 0", {}});
  // Which components the search held at their [analysis] values (pin): those fp_ values are
  // the question asked, the others the answer.
  fields_.push_back({"pinned",
                     "1",
                     "1 where the fixed-point search held the component at its [analysis] value "
                     "(analysis.pin), 0 where it solved for it",
                     {n_},
                     {"state"},
                     {names}});
  if (line_.warm)
    fields_.push_back({"newton_start",
                       "1",
                       "where Newton started: 0 = the job's guess (first point of a warm-start "
                       "block, or the previous point has no fixed point), 1 = the fixed point of "
                       "the previous point along the fastest axis, 2 = the job's guess after the "
                       "warm start failed",
                       {}});
  if (line_.boundaries) AddBoundaryFields(fields_, "boundary_", "the fastest axis", "x");
  if (line_.cross)
    AddBoundaryFields(fields_, "boundary2_", "the second-fastest axis (the grid's second-to-last)",
                      "y");
}

Status StabilityAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  // Along a grid line (warm starts, boundaries) the point is solved by the line's rule and
  // cached for its neighbours; alone, from the job's guess (the same computation when cold).
  const bool on_line = ctx.line && (line_.warm || line_.boundaries);
  SolvedPoint alone;
  if (!on_line) alone = SolvePoint(ctx, nullptr, opt_);
  const SolvedPoint& sp = on_line ? SolveOnLine(ctx, ctx.line->Position(), opt_, line_) : alone;
  if (!sp.status.ok()) return sp.status;  // every field NaN, never the guess (Analysis::Run)
  const poincare::FixedPointResult& fp = sp.fp;
  const FieldSpan pin_field = out["pinned"];
  for (size_t i = 0; i < n_; ++i) pin_field[i] = 0.0;
  for (int i : sp.pinned) pin_field[size_t(i)] = 1.0;
  for (size_t i = 0; i < n_; ++i) out["fp_" + m.State()[i].name].Set(fp.s[i]);
  out["newton_iterations"].Set(fp.iterations);
  out["residual"].Set(fp.residual);
  const FieldSpan jac = out["jacobian"];
  for (size_t i = 0; i < n_; ++i)
    for (size_t j = 0; j < n_; ++j) jac[i * n_ + j] = sp.J(i, j);
  const poincare::Spectrum& spec = sp.spectrum;
  const FieldSpan re = out["eig_re"], im = out["eig_im"];
  for (size_t i = 0; i < n_; ++i) {
    re[i] = spec.all[i].real();
    im[i] = spec.all[i].imag();
  }
  // Fewer effective eigenvalues than n_eff_ (a deflation that removed more) stay NaN.
  const FieldSpan ere = out["eig_eff_re"], eim = out["eig_eff_im"];
  for (size_t i = 0; i < n_eff_ && i < size_t(spec.effective.size()); ++i) {
    ere[i] = spec.effective[i].real();
    eim[i] = spec.effective[i].imag();
  }
  out["lambda_max"].Set(spec.lambda_max);
  out["stable"].Set(spec.lambda_max < 1.0 - opt_.stability_margin ? 1.0 : 0.0);
  if (line_.warm) out["newton_start"].Set(double(int(sp.start)));
  if (line_.boundaries && on_line) {
    const SolvedPoint own = sp;  // a copy: solving the neighbours may drop sp from the cache
    if (line_.cross) WriteBoundary(BoundaryAcross(ctx, own, opt_, line_), "boundary2_", out);
    WriteBoundary(BoundaryToRight(ctx, own, opt_, line_), "boundary_", out);
  }
  return Status::Ok();
}

AnalysisEntry StabilityAnalysis::Entry() {
  return {"stability",
          "fixed point (Newton), Jacobian, eigenvalues, lambda_max and stability per point",
          [](const models::ModelEntry& e) {
            ParamTable t = StateKeys(e);
            std::vector<std::string> words = {"default"};
            for (const models::Component& c : e.state()) words.push_back(c.name);
            t.push_back(ParamSpec::Real("pin", "",
                                        "state component held at its [analysis] value while "
                                        "Newton solves for the others (one per neutral "
                                        "direction; default: the model's own, e.g. y for slip, "
                                        "none for a model without one); stored in the "
                                        "field pinned")
                            .Default(0)
                            .Choices(words));
            for (const ParamSpec& p : poincare::NewtonOptions::Table()) t.push_back(p);
            // Warm starts and boundaries along the fastest axis (issue 17, stability_line.hpp).
            t.push_back(ParamSpec::Real("warm_start", "",
                                        "where Newton starts: none = the job's guess at every "
                                        "point; neighbour = the fixed point of the previous "
                                        "point along the fastest axis, in blocks of warm_block "
                                        "points that each start from the guess (deterministic "
                                        "whatever the threads, shards or resume; the guess "
                                        "again where the warm start fails); stored in "
                                        "newton_start")
                            .Default(0)
                            .Choices({"none", "neighbour"}));
            t.push_back(ParamSpec::Real("warm_block", "1",
                                        "points per warm-start block along the fastest axis")
                            .Default(16)
                            .AtLeast(1)
                            .AtMost(1e9)
                            .Integer());
            t.push_back(ParamSpec::Real("boundaries", "1",
                                        "1: locate the stability boundary (lambda_max = 1) "
                                        "between neighbours along the fastest axis and its type "
                                        "(fold, period doubling, Neimark-Sacker): fields "
                                        "boundary_*; 2: also along the second-fastest axis "
                                        "(both axes of a 2-D map): fields boundary2_*, at "
                                        "about 1/8 more fixed points (chunks of 8 grid lines; "
                                        "up to twice as many where 8 lines are more than an "
                                        "eighth of a thread's points)")
                            .Default(0)
                            .AtLeast(0)
                            .AtMost(2)
                            .Integer());
            for (const ParamSpec& p : poincare::BoundaryOptions::Table()) t.push_back(p);
            return t;
          },
          [](const ParamSet& base, const models::Model& probe, const std::string& file) {
            CheckPin(probe, base, file);
            return std::unique_ptr<Analysis>(new StabilityAnalysis(
                probe, poincare::NewtonOptions::FromParams(base), LineOptionsFrom(base)));
          },
          {},
          0,
          "",
          CheckGrid};
}

}  // namespace hopstab::analyses
