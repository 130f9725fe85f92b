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
#include "analyses/field_writer.hpp"  // the histories are written through it

namespace hopstab::analyses {

// One field per component c: name = prefix + c.name, unit = c.unit (or `unit` when not
// empty), doc = doc_prefix + (c.doc, or c.name when doc_is_name), shape {len} along the
// dimension `dim` ("apex" for n_steps + 1 apices, "step" for n_steps decisions).
void AddComponentFields(std::vector<FieldSpec>& fields, const std::vector<models::Component>& comps,
                        const std::string& prefix, const std::string& doc_prefix, size_t len,
                        const std::string& dim, bool doc_is_name = false,
                        const std::string& unit = "");

}  // namespace hopstab::analyses
