#include "analyses/map_analysis.hpp"

namespace hopstab::analyses {

MapAnalysis::MapAnalysis(const models::Model& probe) {
  for (const models::Component& c : probe.State())
    fields_.push_back({"next_" + c.name, c.unit, "next apex: " + c.doc, {}});
  for (const models::Component& c : probe.Extras()) fields_.push_back({c.name, c.unit, c.doc, {}});
}

Status MapAnalysis::Run(const PointContext& ctx, double* out) const {
  const models::Model& m = ctx.model;
  models::MapResult r = m.Map(InitialState(m, ctx.params), m.NominalInput());
  const size_t n = m.State().size();
  if (r.status.ok())
    for (size_t i = 0; i < n; ++i) out[i] = r.next[i];
  // Extras are written even for a failed step: they say how far it got.
  for (size_t i = 0; i < r.extras.size(); ++i) out[n + i] = r.extras[i];
  return r.status;
}

AnalysisEntry MapAnalysis::Entry() {
  return {"map", "one apex-to-apex return-map step per point",
          [](const models::ModelEntry& e) { return StateKeys(e); },
          [](const ParamSet&, const models::Model& probe, const std::string&) {
            return std::unique_ptr<Analysis>(new MapAnalysis(probe));
          }};
}

}  // namespace hopstab::analyses
