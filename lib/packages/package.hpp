// A model package's registration: its model entry and the analyses that exist only for it.
// Each package defines one `PackageEntry <Name>Package()` in its package.cpp; the list of
// packages is lib/packages/registry.cpp (docs/CONTRACTS.md).
#pragma once

#include <vector>

#include "analyses/analysis.hpp"
#include "models/registry.hpp"

namespace hopstab::packages {

struct PackageEntry {
  models::ModelEntry model;
  // Analyses that make sense only for this model (their entries' `package` is the model's
  // name); the generic analyses are in analyses/registry.cpp.
  std::vector<analyses::AnalysisEntry> analyses;
};

}  // namespace hopstab::packages
