#include "analyses/loop_history.hpp"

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

}  // namespace hopstab::analyses
