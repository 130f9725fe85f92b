// The controller registry: how the closed-loop analyses (`response`, `robustness`,
// `convergence`, `recovery`) learn which apex controllers exist, which models each can control,
// the [analysis] keys each needs and how to build one. Adding a controller = one file pair
// defining its ControllerEntry + one line in controller_registry.cpp.
//
// The [analysis] key `controller` of a model takes the words none (the model's nominal input at
// every apex) and then the names of the entries that apply to the model, in registry order; the
// stored value is the index in that list, so it depends on the model (tslip: none,
// vpp_deadbeat, vpp_lqr, apex, adaptive; aslip: none, apex, adaptive).
// The keys of every applicable entry are offered (a key shared by two entries, or by an entry
// and the analysis, e.g. the target and scale keys, appears once: the first declaration wins).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/params.hpp"
#include "control/controller.hpp"
#include "models/registry.hpp"

namespace hopstab::control {

struct ControllerEntry {
  std::string name;  // the word of the [analysis] key `controller`
  std::string doc;   // one line, with the paper it comes from
  // What a model must offer for the controller to drive it (hopstab list's compatibility
  // table and the `controller` key's choices come from these).
  models::CapabilitySet needs = {};
  bool needs_inputs = false;  // the model must have at least one input
  bool Applies(const models::ModelEntry& m) const {
    return m.capabilities().Covers(needs) && (!needs_inputs || !m.info->inputs.empty());
  }
  // Its [analysis] keys for a model (initial-state names come from the entry).
  std::function<ParamTable(const models::ModelEntry&)> params;
  // Builds the controller for resolved keys `p` and a model built from them. `target` is the
  // analysis' desired apex s_des,0 when it has one (convergence, recovery), else empty (the
  // controller's own keys decide: e.g. target = given, or the initial apex of each run).
  // Throws ConfigError for combinations the model cannot do.
  std::function<std::unique_ptr<Controller>(const ParamSet& p, const models::Model& probe,
                                            const std::string& file, const Vec& target)>
      make;
  // The desired apex the controller aimed at in its last decision, read from its state (for
  // the histories); empty when the controller has none.
  std::function<Vec(const ControllerState&, int n_state)> desired;
};

const std::vector<ControllerEntry>& ControllerRegistry();
const ControllerEntry* FindController(const std::string& name);
// The entries that apply to the model `model`, in registry order.
std::vector<const ControllerEntry*> ControllersFor(const models::ModelInfo& model);

// Appends the rows of `more` whose key `t` does not hold yet.
void AppendKeys(ParamTable& t, const ParamTable& more);

// The key `controller` (none + ControllersFor(e)) and the keys of those entries.
ParamTable ControllerKeys(const models::ModelEntry& e);

// A controller chosen by the `controller` key, with what the runner needs to record it.
struct LoopController {
  const ControllerEntry* entry = nullptr;              // null for controller = none
  std::unique_ptr<Controller> controller;              // null for controller = none
  std::function<Vec(const ControllerState&)> desired;  // empty when the entry has none
  const Controller* get() const { return controller.get(); }
};
// Throws ConfigError when the chosen entry rejects the model or the keys.
LoopController MakeController(const ParamSet& p, const models::Model& probe,
                              const std::string& file, const Vec& target = {});

// Keys of a desired apex s_des,0 shared by the apex controllers and the analyses that measure
// errors against it: target = initial | given, target_<c>.
ParamTable TargetKeys(const models::ModelEntry& e);
// s_des,0 from these keys: `initial` for target = initial, else the target_<c> values.
Vec TargetApex(const models::Model& m, const ParamSet& p, const Vec& initial);
// The eq. (14) scales of Piovan & Byl (scale_<c> keys, declared by ApexControlOptions::Table).
ParamTable ScaleKeys(const models::ModelEntry& e);
Vec Scales(const models::Model& m, const ParamSet& p);

}  // namespace hopstab::control
