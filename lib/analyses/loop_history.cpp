#include "analyses/loop_history.hpp"

#include <algorithm>

namespace hopstab::analyses {

void AddComponentFields(std::vector<FieldSpec>& fields, const std::vector<models::Component>& comps,
                        const std::string& prefix, const std::string& doc_prefix, size_t len,
                        bool doc_is_name, const std::string& unit) {
  for (const models::Component& c : comps)
    fields.push_back({prefix + c.name,
                      unit.empty() ? c.unit : unit,
                      doc_prefix + (doc_is_name ? c.name : c.doc),
                      {len}});
}

void FieldWriter::Series(const std::vector<double>& v, size_t len) {
  std::copy_n(v.begin(), std::min(v.size(), len), o_);
  o_ += len;
}

void FieldWriter::Components(const std::vector<models::Vec>& v, size_t n_comp, size_t len) {
  for (size_t c = 0; c < n_comp; ++c, o_ += len)
    for (size_t k = 0; k < std::min(v.size(), len); ++k) o_[k] = v[k][Eigen::Index(c)];
}

}  // namespace hopstab::analyses
