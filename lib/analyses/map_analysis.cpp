#include "analyses/map_analysis.hpp"

#include "analyses/field_writer.hpp"

namespace hopstab::analyses {

MapAnalysis::MapAnalysis(const models::Model& probe) {
  for (const models::Component& c : probe.State())
    fields_.push_back({"next_" + c.name, c.unit, "next apex: " + c.doc, {}});
  for (const models::StandardOutputInfo& o : models::StandardOutputs())
    if (probe.Info().Reports(o.which))
      fields_.push_back({o.component.name, o.component.unit, o.component.doc, {}});
  for (const models::Component& c : probe.Extras()) fields_.push_back({c.name, c.unit, c.doc, {}});
}

Status MapAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  models::MapResult r = m.Map(InitialState(m, ctx.params), m.NominalInput());
  if (!r.status.ok()) return r.status;  // every field NaN (Analysis::Run)
  // In declaration order (checked), without building field names per point: the map is the
  // cheapest analysis, a few microseconds a point.
  FieldWriter w(fields_, out);
  for (size_t i = 0; i < m.State().size(); ++i) w.Scalar(r.next[Eigen::Index(i)]);
  for (const models::StandardOutputInfo& o : models::StandardOutputs())
    if (m.Info().Reports(o.which)) w.Scalar(r.Standard(o.which));
  for (size_t i = 0; i < m.Extras().size(); ++i) w.Scalar(r.extras.at(i));
  w.Done();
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
