// The model registry: how the CLI, the job parser and `hopstab list` learn about models.
// Adding a model = one file pair implementing Model + one line in registry.cpp.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/params.hpp"
#include "hybrid/options.hpp"
#include "models/model.hpp"

namespace hopstab::models {

struct ModelEntry {
  std::string name;  // the job file's [model] name
  std::string doc;   // one line, with the paper it comes from
  ParamTable params;
  // Section state components (names of the initial-state keys in [analysis]).
  std::vector<Component> state;
  // Builds a model from resolved parameters. Throws ConfigError(file, "model.KEY", ...) when
  // the combination is invalid (e.g. both gamma and k given).
  std::function<std::unique_ptr<Model>(const ParamSet&, const hybrid::IntegratorOptions&,
                                       const std::string& file)>
      make;
};

const std::vector<ModelEntry>& ModelRegistry();
const ModelEntry* FindModel(const std::string& name);

}  // namespace hopstab::models
