#include <cmath>

#include "analyses/analysis.hpp"
#include "common/units.hpp"

namespace hopstab::analyses {

models::Vec InitialState(const models::Model& m, const ParamSet& p) {
  const auto& comps = m.State();
  models::Vec s(comps.size());
  for (size_t i = 0; i < comps.size(); ++i) s[i] = p.Get(comps[i].name);
  return s;
}

ParamTable StateKeys(const models::ModelEntry& e) {
  ParamTable t;
  for (const models::Component& c : e.state()) {
    ParamSpec p =
        ParamSpec::Real(c.name, c.unit, "initial apex state (or fixed-point guess): " + c.doc);
    // Ranges from what the component is, where that is clear from its declaration: a
    // height (apex height, CoM or body height: a length the model calls a height) is above
    // the ground, so a negative one is refused at load rather than failing every point.
    const auto dim = DimensionOf(c.unit);
    if (dim && *dim == *DimensionOf("m") && c.doc.find("height") != std::string::npos) p.AtLeast(0);
    t.push_back(p);
  }
  return t;
}

}  // namespace hopstab::analyses
