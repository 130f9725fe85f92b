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
// empty), doc = doc_prefix + (c.doc, or c.name when doc_is_name), shape {len}.
void AddComponentFields(std::vector<FieldSpec>& fields, const std::vector<models::Component>& comps,
                        const std::string& prefix, const std::string& doc_prefix, size_t len,
                        bool doc_is_name = false, const std::string& unit = "");

// A cursor over a point's output buffer, written in Fields() order.
class FieldWriter {
 public:
  explicit FieldWriter(double* out) : o_(out) {}
  void Scalar(double v) { *o_++ = v; }
  // A field of `len` slots: the first v.size() (at most len) are v.
  void Series(const std::vector<double>& v, size_t len);
  // n_comp fields of `len` slots each, field c holding v[k][c].
  void Components(const std::vector<models::Vec>& v, size_t n_comp, size_t len);
  // Leaves `len` slots as they are.
  void Skip(size_t len) { o_ += len; }
  double* position() const { return o_; }

 private:
  double* o_;
};

}  // namespace hopstab::analyses
