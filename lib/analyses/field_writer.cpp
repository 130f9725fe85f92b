#include "analyses/field_writer.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace hopstab::analyses {

FieldSpan FieldWriter::Next(size_t len) {
  if (next_ >= fields_.size())
    throw std::logic_error("FieldWriter: more writes than the " + std::to_string(fields_.size()) +
                           " fields declared");
  const FieldSpec& f = fields_[next_];
  const size_t want = f.shape.empty() ? 0 : len;  // a scalar is written with len 0
  if ((f.shape.empty() ? 0 : f.size()) != want)
    throw std::logic_error("FieldWriter: field " + f.name + " has " + std::to_string(f.size()) +
                           " slots, the write has " + std::to_string(len));
  return out_.Field(next_++);
}

void FieldWriter::Scalar(double v) { Next(0).Set(v); }

void FieldWriter::Series(const std::vector<double>& v, size_t len) { Next(len).Assign(v); }

void FieldWriter::Components(const std::vector<models::Vec>& v, size_t n_comp, size_t len) {
  for (size_t c = 0; c < n_comp; ++c) {
    const FieldSpan f = Next(len);
    for (size_t k = 0; k < std::min(v.size(), len); ++k) f[k] = v[k][Eigen::Index(c)];
  }
}

void FieldWriter::Done() const {
  if (next_ != fields_.size())
    throw std::logic_error("FieldWriter: " + std::to_string(next_) + " of " +
                           std::to_string(fields_.size()) + " fields written");
}

}  // namespace hopstab::analyses
