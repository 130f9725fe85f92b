#include "analyses/analysis.hpp"

namespace hopstab::analyses {

models::Vec InitialState(const models::Model& m, const ParamSet& p) {
  const auto& comps = m.State();
  models::Vec s(comps.size());
  for (size_t i = 0; i < comps.size(); ++i) s[i] = p.Get(comps[i].name);
  return s;
}

ParamTable StateKeys(const models::ModelEntry& e) {
  ParamTable t;
  for (const models::Component& c : e.state) {
    ParamSpec p;
    p.key = c.name;
    p.unit = c.unit;
    p.doc = "initial apex state (or fixed-point guess): " + c.doc;
    t.push_back(p);
  }
  return t;
}

}  // namespace hopstab::analyses
