#include "packages/registry.hpp"

#include "packages/aslip/package.hpp"
#include "packages/moving_mass/package.hpp"
#include "packages/sea_leg/package.hpp"
#include "packages/slip/package.hpp"
#include "packages/tslip/package.hpp"

namespace hopstab::packages {

const std::vector<PackageEntry>& Packages() {
  // One line per package. The order is the order of `hopstab list` and of the error messages.
  static const std::vector<PackageEntry> r = {
      SlipPackage(), TslipPackage(), MovingMassPackage(), AslipPackage(), SeaLegPackage(),
  };
  return r;
}

const std::vector<models::ModelEntry>& Models() {
  static const std::vector<models::ModelEntry> m = [] {
    std::vector<models::ModelEntry> v;
    for (const PackageEntry& p : Packages()) v.push_back(p.model);
    return v;
  }();
  return m;
}

const models::ModelEntry* FindModel(const std::string& name) {
  for (const models::ModelEntry& e : Models())
    if (e.name() == name) return &e;
  return nullptr;
}

const std::vector<analyses::AnalysisEntry>& Analyses() {
  static const std::vector<analyses::AnalysisEntry> a = [] {
    std::vector<analyses::AnalysisEntry> v = analyses::GenericAnalyses();
    for (const PackageEntry& p : Packages())
      for (analyses::AnalysisEntry e : p.analyses) {
        e.package = p.model.name();
        v.push_back(std::move(e));
      }
    return v;
  }();
  return a;
}

const analyses::AnalysisEntry* FindAnalysis(const std::string& name) {
  for (const analyses::AnalysisEntry& e : Analyses())
    if (e.name == name) return &e;
  return nullptr;
}

std::string Incompatibility(const analyses::AnalysisEntry& a, const models::ModelEntry& m) {
  if (!a.package.empty() && a.package != m.name()) return "only for model " + a.package;
  for (const auto& [c, name] : models::AllCapabilities())
    if (a.needs.Has(c) && !m.capabilities().Has(c)) return "needs capability " + name;
  for (const models::StandardOutputInfo& o : models::StandardOutputs())
    if ((a.needs_outputs & unsigned(o.which)) && !m.info->Reports(o.which))
      return "needs standard output " + o.component.name;
  return {};
}

std::string ModelsFor(const analyses::AnalysisEntry& a) {
  std::string s;
  for (const models::ModelEntry& m : Models())
    if (Incompatibility(a, m).empty()) s += (s.empty() ? "" : ", ") + m.name();
  return s;
}

}  // namespace hopstab::packages
