#include "models/registry.hpp"

#include "models/slip.hpp"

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
  };
  return r;
}

const ModelEntry* FindModel(const std::string& name) {
  for (const ModelEntry& e : ModelRegistry())
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace hopstab::models
