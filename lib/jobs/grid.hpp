// The parameter grid of a job: axes over [model], [analysis] or [integrator] keys, combined as a
// cartesian product (default), zipped lists, or seeded random samples.
//
// Axis syntax in [grid] (values converted to SI; the unit may follow the closing bracket):
//   model.theta_td = linspace(100, 130, 31) deg
//   analysis.xdot  = 1, 2, 3.5
//   integrator.rtol = 1e-6, 1e-8, 1e-10  (a tolerance-convergence study in one job)
//   model.gamma    = uniform(20, 200)          (random mode only; needs `samples = N`)
// Point order: row-major over the axes in file order (the last axis varies fastest).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hopstab::jobs {

enum class GridMode { kCartesian, kZip, kRandom };

struct Axis {
  std::string key;             // "model.theta_td"
  std::string section;         // "model", "analysis" or "integrator"
  std::string name;            // "theta_td"
  std::string spec;            // the text as written (for provenance)
  std::string unit;            // unit as written ("deg"), "" if none
  double factor = 1.0;         // SI value = written value * factor
  std::vector<double> values;  // SI values (random mode: filled by Grid::Expand)
  // An enumerated key's axis ("model.stance = numerical, approximate"): values are the choice
  // indices (as the key's ParamSet value is), labels the choice names, one per value.
  std::vector<std::string> labels;
  double lo = 0, hi = 0;  // random mode: uniform bounds (SI)
  // A linspace parsed with materialise = false: its length and end points (in the written
  // unit), values empty until Materialise() (LoadJob counts and sizes the whole job before it
  // allocates a value).
  std::uint64_t lazy_n = 0;
  double lazy_lo = 0, lazy_hi = 0;

  std::uint64_t Count() const { return lazy_n ? lazy_n : values.size(); }
  // SI end values (a lazy linspace's too: the same product Materialise() computes).
  double First() const { return lazy_n ? lazy_lo * factor : values.front(); }
  double Last() const {
    return lazy_n ? (lazy_n == 1 ? lazy_lo : lazy_hi) * factor : values.back();
  }
  void Materialise();  // fills `values` of a lazy linspace (no-op otherwise)
};

class Grid {
 public:
  GridMode mode = GridMode::kCartesian;
  std::vector<Axis> axes;
  std::uint64_t samples = 0;  // random mode
  std::uint64_t seed = 0;     // random mode: [job] seed

  // Number of points.
  std::uint64_t Size() const;
  // Shape of the result datasets: one dim per axis (cartesian) or a single dim.
  std::vector<std::uint64_t> Shape() const;
  // Value of axis `a` at point `index` (SI).
  double Value(std::uint64_t index, size_t a) const;
  // Random mode: draw the samples (deterministic in seed and index).
  void Expand();
};

// Parses one axis spec; throws ConfigError(file, "grid.<key>", ...) when malformed, or when
// it has more than `max_values` values (checked before any is materialised: a
// linspace(a, b, 1e9) is refused at once, not after 8 GB). With `materialise` false a
// linspace only records its length and end points (Axis::lazy_n; Materialise() later).
Axis ParseAxis(const std::string& file, const std::string& key, const std::string& text,
               GridMode mode, std::uint64_t max_values = UINT64_MAX, bool materialise = true);
GridMode ParseGridMode(const std::string& file, const std::string& text);

// SplitMix64: a counter-based generator, so the i-th random sample does not depend on how
// many threads drew the others.
std::uint64_t SplitMix64(std::uint64_t x);
double UniformAt(std::uint64_t seed, std::uint64_t index, std::uint64_t stream);

}  // namespace hopstab::jobs
