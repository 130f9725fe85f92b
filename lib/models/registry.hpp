// What a model package registers: its declaration (ModelInfo), its parameter table (from its
// declarative spec, models/spec.hpp) and how to build it. The list of packages is
// lib/packages/registry.cpp (one line per package); lookups are packages::FindModel.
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
  const ModelInfo* info = nullptr;  // the package's declaration (name, doc, state, ...)
  ParamTable params;
  // Builds a model from resolved parameters. Throws ConfigError(file, "model.KEY", ...) when
  // the combination is invalid (e.g. both gamma and k given).
  std::function<std::unique_ptr<Model>(const ParamSet&, const hybrid::IntegratorOptions&,
                                       const std::string& file)>
      make;

  // From the package's ModelInfo, declared once there.
  const std::string& name() const { return info->name; }  // the job file's [model] name
  const std::string& doc() const { return info->doc; }    // one line, with its paper
  // Section state components (names of the initial-state keys in [analysis]).
  const std::vector<Component>& state() const { return info->state; }
  CapabilitySet capabilities() const { return info->capabilities; }

  // The entry of a package's model class M: M::Describe() is its ModelInfo, P = M's
  // parameter struct with Spec() (a ParamSpecBinder<P>).
  template <class M, class P>
  static ModelEntry For() {
    ModelEntry e;
    e.info = &M::Describe();
    e.params = P::Spec().Table();
    e.make = [](const ParamSet& p, const hybrid::IntegratorOptions& o,
                const std::string& file) -> std::unique_ptr<Model> {
      return std::make_unique<M>(P::Spec().Make(p, file), o);
    };
    return e;
  }
};

}  // namespace hopstab::models
