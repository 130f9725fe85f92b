// The catalogue: every registered model package, every analysis (generic and package-owned),
// and which model / analysis / controller combinations work, from their declared needs.
#pragma once

#include <string>
#include <vector>

#include "analyses/analysis.hpp"
#include "control/controller_registry.hpp"
#include "models/registry.hpp"
#include "packages/package.hpp"

namespace hopstab::packages {

// One line per package in registry.cpp.
const std::vector<PackageEntry>& Packages();

const std::vector<models::ModelEntry>& Models();
const models::ModelEntry* FindModel(const std::string& name);
// The generic analyses, then the package-owned ones in package order.
const std::vector<analyses::AnalysisEntry>& Analyses();
const analyses::AnalysisEntry* FindAnalysis(const std::string& name);

// Empty when analysis `a` works with model `m`, else why not ("needs capability
// vpp_posture", "only for model aslip", "needs standard output step_time").
std::string Incompatibility(const analyses::AnalysisEntry& a, const models::ModelEntry& m);
// The models `a` works with, comma-separated ("" when none).
std::string ModelsFor(const analyses::AnalysisEntry& a);

}  // namespace hopstab::packages
