#include "analyses/loop_history.hpp"

#include <algorithm>
#include <stdexcept>

namespace hopstab::analyses {

void AddComponentFields(std::vector<FieldSpec>& fields, const std::vector<models::Component>& comps,
                        const std::string& prefix, const std::string& doc_prefix, size_t len,
                        const std::string& dim, bool doc_is_name, const std::string& unit) {
  for (const models::Component& c : comps)
    fields.push_back({prefix + c.name,
                      unit.empty() ? c.unit : unit,
                      doc_prefix + (doc_is_name ? c.name : c.doc),
                      {len},
                      {dim}});
}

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
