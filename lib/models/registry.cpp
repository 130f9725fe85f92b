#include "models/registry.hpp"

#include "models/aslip.hpp"
#include "models/moving_mass.hpp"
#include "models/slip.hpp"
#include "models/tslip.hpp"

namespace hopstab::models {
namespace {
std::unique_ptr<Model> MakeSlip(const ParamSet& p, const hybrid::IntegratorOptions& o,
                                const std::string& file) {
  return std::make_unique<SlipModel>(SlipParams::FromParams(p, file), o);
}
}  // namespace

const std::vector<ModelEntry>& ModelRegistry() {
  // One line per model.
  static const std::vector<ModelEntry> r = {
      {"slip", "passive SLIP (Piovan & Byl, sec. II-A)", SlipParams::Table(),
       {{"y", "m", "apex height"}, {"xdot", "m/s", "forward speed at apex"}}, MakeSlip},
      {"tslip", "trunk-SLIP with VBLA and VPP posture control (Sharbafi et al., sec. II)", TslipParams::Table(), {{"y", "m", "CoM apex height"}, {"phi", "rad", "trunk angle (pi/2 upright)"}, {"xdot", "m/s", "forward speed at apex"}, {"phidot", "rad/s", "trunk angular velocity at apex"}}, [](const ParamSet& p, const hybrid::IntegratorOptions& o, const std::string& f) -> std::unique_ptr<Model> { return std::make_unique<TslipModel>(TslipParams::FromParams(p, f), o); }},
      {"moving_mass", "1-D moving-mass hopper, single or double spring (Ambrose & Ames, sec. II)", MovingMassParams::Table(), {{"z_b", "m", "body height at apex"}, {"y", "m", "parallel-spring deflection at apex"}, {"ydot", "m/s", "y' at apex"}, {"delta", "m", "series-spring deflection at apex"}, {"deltadot", "m/s", "delta' at apex"}}, [](const ParamSet& p, const hybrid::IntegratorOptions& o, const std::string& f) -> std::unique_ptr<Model> { return std::make_unique<MovingMassModel>(MovingMassParams::FromParams(p, f), o); }},
      {"aslip", "active SLIP, two-element actuation l_act = l_nl + l_c (Piovan & Byl, sec. II-B, III)", AslipParams::Table(), {{"y", "m", "apex height"}, {"xdot", "m/s", "forward speed at apex"}}, [](const ParamSet& p, const hybrid::IntegratorOptions& o, const std::string& f) -> std::unique_ptr<Model> { return std::make_unique<AslipModel>(AslipParams::FromParams(p, f), o); }},
  };
  return r;
}

const ModelEntry* FindModel(const std::string& name) {
  for (const ModelEntry& e : ModelRegistry())
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace hopstab::models
