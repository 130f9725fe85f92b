// Fixed-shape history blocks of a closed-loop run (control::ClosedLoopRun), shared by the
// `response`, `convergence` and `recovery` analyses: declaring one field per model component
// and writing per-apex / per-decision series into a point's output buffer.
//
// Histories have a fixed length (n_steps + 1 apices, n_steps decisions) and a valid count
// field; the slots past the valid entries keep the NaN the runner pre-fills.
#pragma once

#include <string>
#include <vector>

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

// One field per component c: name = prefix + c.name, unit = c.unit (or `unit` when not
// empty), doc = doc_prefix + (c.doc, or c.name when doc_is_name), shape {len} along the
// dimension `dim` ("apex" for n_steps + 1 apices, "step" for n_steps decisions).
void AddComponentFields(std::vector<FieldSpec>& fields, const std::vector<models::Component>& comps,
                        const std::string& prefix, const std::string& doc_prefix, size_t len,
                        const std::string& dim, bool doc_is_name = false,
                        const std::string& unit = "");

// A cursor over a point's fields in Fields() order: each call fills the next field (or the
// next n_comp fields) and checks that its length is the one the caller writes, so a write
// out of order is an error, not a wrong dataset. Done() checks every field was visited.
class FieldWriter {
 public:
  FieldWriter(const std::vector<FieldSpec>& fields, const PointOutput& out)
      : fields_(fields), out_(out) {}
  void Scalar(double v);
  // A field of `len` slots: the first v.size() (at most len) are v.
  void Series(const std::vector<double>& v, size_t len);
  // n_comp fields of `len` slots each, field c holding v[k][c].
  void Components(const std::vector<models::Vec>& v, size_t n_comp, size_t len);
  // The next field, for writes the helpers above do not cover.
  FieldSpan Next(size_t len);
  void Done() const;

 private:
  const std::vector<FieldSpec>& fields_;
  const PointOutput& out_;
  size_t next_ = 0;
};

}  // namespace hopstab::analyses
