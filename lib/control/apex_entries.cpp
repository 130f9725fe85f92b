#include "control/apex_entries.hpp"

#include <cmath>

#include "control/apex_control.hpp"

namespace hopstab::control {
namespace {
constexpr double kPaperSigma = 0.8;  // sec. V-B, Fig. 11

ParamTable ApexKeys(const models::ModelEntry& e) {
  ParamTable t = TargetKeys(e);
  for (const models::Component& s : e.state())
    t.push_back(ParamSpec::Real("sigma_" + s.name, "1",
                                "adaptive gain of eqs. (15)-(16) for " + s.name + " (paper: 0.8)")
                    .Default(kPaperSigma)
                    .AtLeast(0)
                    .Below(1));
  for (const ParamSpec& p : ApexControlOptions::Table(e.state())) t.push_back(p);
  return t;
}

ControllerEntry Entry(const std::string& name, bool adaptive, const std::string& doc) {
  ControllerEntry e;
  e.name = name;
  e.doc = doc;
  e.needs_inputs = true;  // any model with an input: the optimiser needs only the map
  e.params = ApexKeys;
  e.make = [adaptive](const ParamSet& p, const models::Model& probe, const std::string& file,
                      const Vec& target) -> std::unique_ptr<Controller> {
    ApexControlOptions o = ApexControlOptions::FromParams(p, probe, file);
    Vec sigma;
    if (adaptive) {
      sigma.resize(Eigen::Index(probe.State().size()));
      for (size_t c = 0; c < probe.State().size(); ++c)
        sigma[Eigen::Index(c)] = p.Get("sigma_" + probe.State()[c].name);
    }
    // s_des,0: the analysis' own, else target = given, else (empty) the first apex of each run.
    const Vec t = target.size() ? target : TargetApex(probe, p, Vec());
    return std::make_unique<ApexController>(std::move(o), t, sigma);
  };
  e.desired = [](const ControllerState& st, int ns) {
    return st.memory.size() >= 2 * ns ? ApexController::Desired(st, ns)
                                      : Vec(Vec::Constant(ns, std::nan("")));
  };
  return e;
}
}  // namespace

ControllerEntry ApexEntry() {
  return Entry("apex", false,
               "one-step apex control: the input minimising eq. (14) to s_des,0 (Piovan & Byl, "
               "sec. V-A)");
}

ControllerEntry AdaptiveEntry() {
  return Entry("adaptive", true,
               "apex control with the desired-apex update of eqs. (15)-(16) (Piovan & Byl, "
               "sec. V-B)");
}

}  // namespace hopstab::control
