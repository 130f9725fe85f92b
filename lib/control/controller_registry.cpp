#include "control/controller_registry.hpp"

#include <limits>

#include "common/errors.hpp"
#include "control/apex_control.hpp"
#include "control/apex_entries.hpp"
#include "control/vpp_entries.hpp"

namespace hopstab::control {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

const std::vector<ControllerEntry>& ControllerRegistry() {
  // One line per controller. The order fixes the index stored for the `controller` key among
  // the entries that apply to a model: append new controllers at the end.
  static const std::vector<ControllerEntry> r = {
      VppDeadBeatEntry(),
      VppLqrEntry(),
      ApexEntry(),
      AdaptiveEntry(),
  };
  return r;
}

const ControllerEntry* FindController(const std::string& name) {
  for (const ControllerEntry& e : ControllerRegistry())
    if (e.name == name) return &e;
  return nullptr;
}

std::vector<const ControllerEntry*> ControllersFor(const models::ModelInfo& model) {
  std::vector<const ControllerEntry*> v;
  for (const ControllerEntry& e : ControllerRegistry())
    if (model.capabilities.Covers(e.needs) && (!e.needs_inputs || !model.inputs.empty()))
      v.push_back(&e);
  return v;
}

void AppendKeys(ParamTable& t, const ParamTable& more) {
  for (const ParamSpec& p : more)
    if (!FindParam(t, p.key)) t.push_back(p);
}

ParamTable ControllerKeys(const models::ModelEntry& e) {
  ParamTable t;
  ParamSpec c;
  c.key = "controller";
  c.unit = "";
  c.choices = {"none"};
  c.doc = "apex controller in the loop: none (the model's nominal input)";
  const std::vector<const ControllerEntry*> list = ControllersFor(*e.info);
  for (const ControllerEntry* ce : list) {
    c.choices.push_back(ce->name);
    c.doc += ", " + ce->name;
  }
  c.doc += " (hopstab list: controllers)";
  t.push_back(c);
  for (const ControllerEntry* ce : list) AppendKeys(t, ce->params(e));
  return t;
}

LoopController MakeController(const ParamSet& p, const models::Model& probe,
                              const std::string& file, const Vec& target) {
  LoopController lc;
  const int kind = int(p.Get("controller"));
  if (kind == 0) return lc;
  const std::vector<const ControllerEntry*> list = ControllersFor(probe.Info());
  if (kind < 0 || kind > int(list.size()))
    throw ConfigError(file, "analysis.controller",
                      "no controller " + std::to_string(kind) + " for model " + probe.Name());
  lc.entry = list[size_t(kind - 1)];
  lc.controller = lc.entry->make(p, probe, file, target);
  if (lc.entry->desired) {
    const int ns = int(probe.State().size());
    auto d = lc.entry->desired;
    lc.desired = [d, ns](const ControllerState& st) { return d(st, ns); };
  }
  return lc;
}

ParamTable TargetKeys(const models::ModelEntry& e) {
  ParamTable t;
  ParamSpec tg;
  tg.key = "target";
  tg.unit = "";
  tg.doc = "s_des,0: the initial apex (initial) or the target_<component> keys (given)";
  tg.choices = {"initial", "given"};
  t.push_back(tg);
  for (const models::Component& s : e.state())
    t.push_back(
        ParamSpec::Real("target_" + s.name, s.unit, "desired apex (target = given): " + s.doc)
            .Default(0.0)
            .AtMost(kInf));
  return t;
}

Vec TargetApex(const models::Model& m, const ParamSet& p, const Vec& initial) {
  if (int(p.Get("target")) == 0) return initial;
  Vec t(Eigen::Index(m.State().size()));
  for (size_t c = 0; c < m.State().size(); ++c)
    t[Eigen::Index(c)] = p.Get("target_" + m.State()[c].name);
  return t;
}

ParamTable ScaleKeys(const models::ModelEntry& e) {
  ParamTable t;
  for (const ParamSpec& p : ApexControlOptions::Table(e.state()))
    if (p.key.rfind("scale_", 0) == 0) t.push_back(p);
  return t;
}

Vec Scales(const models::Model& m, const ParamSet& p) {
  Vec s(Eigen::Index(m.State().size()));
  for (size_t c = 0; c < m.State().size(); ++c)
    s[Eigen::Index(c)] = p.Get("scale_" + m.State()[c].name);
  return s;
}

}  // namespace hopstab::control
