// The analysis interface: what one grid point computes and the fixed-shape fields it fills.
//
// An analysis is built once per job (from the job's [analysis] section and the model's
// registry entry) and is immutable; Run() is called concurrently for different points.
// Fields are float64 arrays whose shapes are fixed for the whole job (histories have a fixed
// length and a valid-count field), so the store can lay them out as grid-shaped datasets.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/params.hpp"
#include "common/status.hpp"
#include "hybrid/options.hpp"
#include "models/model.hpp"
#include "models/registry.hpp"

namespace hopstab::analyses {

struct FieldSpec {
  std::string name;           // dataset name under /results
  std::string units;          // "m", "rad", "1", ...
  std::string doc;            // one line
  std::vector<size_t> shape;  // per-point shape; {} for a scalar
  // One name per entry of `shape` (xarray dimension names; a name means one length in every
  // field of a job, so histories of n + 1 apexes and n steps use different names). Empty:
  // the store names them <field>_d<k>.
  std::vector<std::string> dims = {};
  // Per trailing dimension: coordinate labels (e.g. state names for Jacobian rows), or {}.
  std::vector<std::vector<std::string>> labels = {};
  // Run-dependent (timings, CPU time): stored under /timings, outside the result's identity.
  bool run_dependent = false;
  size_t size() const {
    size_t n = 1;
    for (size_t d : shape) n *= d;
    return n;
  }
};

class GridLine;

// Everything one point needs: its model (built from this point's parameters), the analysis
// parameters of this point ([analysis] keys, with grid overrides applied) and the options.
struct PointContext {
  const models::Model& model;
  const ParamSet& params;     // [analysis] values of this point, including initial-state keys
  std::uint64_t point_index;  // linear index in the grid (for seeding per-point randomness)
  std::uint64_t seed;         // the job's seed ([job] seed)
  // The point's [model] values and the integrator options the model was built from: a
  // package's own analyses rebuild their concrete model from them (the typed path that needs
  // no cast, docs/CONTRACTS.md). Null in contexts without a job.
  const ParamSet* model_params = nullptr;
  const hybrid::IntegratorOptions* integrator = nullptr;
  // The grid line through this point along the fastest axis (warm starts and boundaries of
  // `stability`); null outside a job's sweep.
  GridLine* line = nullptr;
};

// What an analysis keeps between the points one worker evaluates (stability's neighbour
// cache). Owned by the worker's GridLine; the analysis defines the subclass and a tag (the
// address of a static of its own) that says the scratch is its kind, so it can static_cast
// without RTTI.
struct LineScratch {
  virtual ~LineScratch() = default;
  virtual const void* Tag() const = 0;
};

// The grid line through a point along the grid's fastest-varying axis: the last axis of a
// cartesian grid, the whole point list of a zip or random grid. Position k of the line is
// grid index LineStart() + k. One per worker thread (the job's point evaluator implements
// it), so a worker may carry state from point to point; a point's result must still depend
// only on the job and its index, so what an analysis carries must be exactly what it would
// recompute (docs/ARCHITECTURE.md "Determinism").
class GridLine {
 public:
  virtual ~GridLine() = default;
  virtual std::uint64_t LineStart() const = 0;
  virtual std::uint64_t Position() const = 0;  // of the point being evaluated
  virtual std::uint64_t Length() const = 0;
  // The fast axis' SI value at position k.
  virtual double Value(std::uint64_t k) const = 0;
  // Calls f with the context of position k of this line (another grid point: its model,
  // parameters and options, built as for its own evaluation), or of the fast axis set to an
  // arbitrary value v (between grid values: boundary location; only for a numeric [model] or
  // [analysis] axis of a cartesian grid, see AnalysisEntry::check_grid). A point that cannot
  // be built (a model refusing the parameters) gives kInvalidPoint without calling f.
  using PointFn = std::function<Status(const PointContext&)>;
  Status AtPosition(std::uint64_t k, const PointFn& f) { return AtIndex(LineStart() + k, f); }
  virtual Status AtValue(double v, const PointFn& f) = 0;
  // Calls f with the context of grid point `index`, on this line or another one.
  virtual Status AtIndex(std::uint64_t index, const PointFn& f) = 0;

  // The cross axis: the grid's second-fastest axis (the rows of a 2-D map; stability's
  // boundaries = 2). This point's neighbour along it is position Position() of the next
  // line, which starts at LineStart() + Length(). False without one: a grid of fewer than two
  // axes or not cartesian, or this point at the cross axis' last value.
  virtual bool HasCrossNeighbour() const { return false; }
  // The cross axis' SI value at this point's coordinate (d = 0) or its neighbour's (d = 1).
  virtual double CrossValue(int d) const {
    (void)d;
    return 0.0;
  }
  // Calls f with the context of this point with the cross axis set to v (between grid
  // values: boundary location; only for a numeric [model] or [analysis] cross axis).
  virtual Status AtCrossValue(double v, const PointFn& f) {
    (void)v;
    (void)f;
    return Status::Fail(Outcome::kInvalidPoint, "the grid has no cross axis");
  }

  std::unique_ptr<LineScratch> scratch;
};

// What LoadJob tells an analysis about the grid's fastest axis (AnalysisEntry::check_grid).
struct FastAxis {
  bool cartesian = true;  // false: zip or random (the line is the point list)
  std::string key;        // "model.r_vpp"; "" for a grid without axes
  bool numeric = false;   // a [model] or [analysis] key that takes any value between its grid
                          // values (not an enumerated or integer key, not [integrator])
  // The same of the second-fastest (cross) axis; cross_key "" for a grid of fewer than two
  // axes.
  std::string cross_key;
  bool cross_numeric = false;
};

// A point's output buffer seen through its fields: every write names its field and is
// bounds-checked, so a write cannot land in another field's slots.
class FieldSpan {
 public:
  FieldSpan(const FieldSpec* spec, double* data) : spec_(spec), data_(data) {}
  size_t size() const { return spec_->size(); }
  double& operator[](size_t i) const;  // throws std::logic_error past the end (a bug)
  double& operator*() const { return (*this)[0]; }
  void Set(double v) const;  // a scalar field's value
  // The first min(v.size(), size()) slots from v (histories shorter than their field).
  void Assign(const std::vector<double>& v) const;

 private:
  const FieldSpec* spec_;
  double* data_;
};

class PointOutput {
 public:
  PointOutput(const std::vector<FieldSpec>& fields, double* data);
  // The field `name` (throws std::logic_error for a name the analysis did not declare).
  FieldSpan operator[](const std::string& name) const;
  FieldSpan Field(size_t index) const;
  void FillNaN() const;

 private:
  const std::vector<FieldSpec>& fields_;
  double* data_;
  size_t total_ = 0;
};

class Analysis {
 public:
  virtual ~Analysis() = default;
  virtual const std::vector<FieldSpec>& Fields() const = 0;
  // Computes one point into `out` (the sum of the field sizes, in Fields() order). A point
  // whose status is not kOk is NaN in every field (so a filter on any field never picks a
  // failed point's leftovers); so is a point whose computation throws.
  Status Run(const PointContext& ctx, double* out) const;
  // Analyses whose fields carry their own validity (closed-loop histories with a valid-count
  // field; per-clearance optimiser status codes) keep what they wrote up to a failure: where
  // the run ended is the result. Every other analysis is NaN in every field on failure.
  virtual bool KeepsPartialResults() const { return false; }
  // Whole grid lines a scheduling chunk should span (0: no preference). An analysis that
  // reuses a worker's work on the next line (stability's cross-axis boundaries) asks for
  // chunks of several lines, so that most lines it looks ahead to are its own next ones.
  virtual std::uint64_t PreferredChunkLines() const { return 0; }

 protected:
  // The analysis proper: fills `out` by field name. Slots not written stay NaN.
  virtual Status Compute(const PointContext& ctx, const PointOutput& out) const = 0;
};

// Registry entry. `params` lists the [analysis] keys of this analysis for a given model (the
// model's state components appear as initial-state keys, e.g. y, xdot).
struct AnalysisEntry {
  std::string name;
  std::string doc;
  std::function<ParamTable(const models::ModelEntry&)> params;
  // Builds the analysis for a job. `base` holds the [analysis] values without grid overrides;
  // `probe` is the model built from the base parameters (to learn dimensions and names).
  // Throws ConfigError for combinations the analysis cannot do with this model.
  std::function<std::unique_ptr<Analysis>(const ParamSet& base, const models::Model& probe,
                                          const std::string& file)>
      make;
  // What a model must offer (packages::Incompatibility checks these before make()).
  models::CapabilitySet needs = {};
  unsigned needs_outputs = 0;  // bit set over models::StandardOutput
  // The package that owns the analysis (set by the package registry), "" for generic ones.
  std::string package = {};
  // Optional: refuses a grid the job's [analysis] values cannot use (stability's boundaries
  // need a numeric fastest axis); throws ConfigError naming the key.
  std::function<void(const ParamSet& base, const FastAxis& fast, const std::string& file)>
      check_grid = {};
};

// The generic analyses (analyses/registry.cpp); with the package-owned ones they form
// packages::Analyses().
const std::vector<AnalysisEntry>& GenericAnalyses();

// Helpers shared by analyses.
// The section state given by the [analysis] initial-state keys, in the model's order.
models::Vec InitialState(const models::Model& m, const ParamSet& p);
// Table rows for the model's state components: the initial (or guessed) apex state keys.
ParamTable StateKeys(const models::ModelEntry& e);

}  // namespace hopstab::analyses
