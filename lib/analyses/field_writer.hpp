// Ordered, length-checked writes of a point's fields (beside PointOutput's by-name writes):
// the cheapest analyses (map, vpp_control, aslip_error) and the closed-loop histories write
// their fields in declaration order without building field names per point.
#pragma once

#include <vector>

#include "analyses/analysis.hpp"

namespace hopstab::analyses {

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
