#include "control/vpp_entries.hpp"

#include <limits>

#include "common/errors.hpp"
#include "control/vpp_gains.hpp"

namespace hopstab::control {
namespace {
constexpr double kDefaultYDesign = 1.125;  // nominal hopping height y* (sec. II-B) [m]

// VppController with "no objective" made explicit in the decision info.
class VppLoopController : public Controller {
 public:
  VppLoopController(const VppDesign& d, double y_nominal) : c_(d, y_nominal) {}
  Status Decide(const models::Model& m, const Vec& s, ControllerState& st, Vec* u,
                DecisionInfo* info) const override {
    const Status r = c_.Decide(m, s, st, u, info);
    if (info) info->cost = std::numeric_limits<double>::quiet_NaN();
    return r;
  }

 private:
  VppController c_;
};

ControllerEntry VppEntry(const std::string& name, int method, const std::string& doc) {
  ControllerEntry e;
  e.name = name;
  e.doc = doc;
  e.needs = models::Capability::kVppPosture;
  e.params = [](const models::ModelEntry&) { return VppDesignKeys(); };
  e.make = [method](const ParamSet& p, const models::Model& probe, const std::string& file,
                    const Vec&) -> std::unique_ptr<Controller> {
    if (!probe.AsVppPosture())
      throw ConfigError(file, "analysis.controller",
                        "the VPP controllers need the vpp_posture capability, model " +
                            probe.Name() + " has none");
    VppDesign d = VppDesign::FromParams(p);
    d.method = method;
    return std::make_unique<VppLoopController>(d, p.Get("y_design"));
  };
  return e;
}
}  // namespace

ParamTable VppDesignKeys() {
  ParamTable t;
  t.push_back({"y_design", "m", kDefaultYDesign, 0, std::numeric_limits<double>::infinity(), false,
               false, "apex height of the nominal fixed point S* the gains are designed at"});
  for (const ParamSpec& p : VppDesign::Table()) t.push_back(p);
  for (const ParamSpec& p : poincare::NewtonOptions::Table()) t.push_back(p);
  return t;
}

ControllerEntry VppDeadBeatEntry() {
  return VppEntry("vpp_deadbeat", VppDesign::kDeadBeat,
                  "TSLIP VPP angle gamma = -K X, dead-beat K (Sharbafi et al., VPPC-DB)");
}

ControllerEntry VppLqrEntry() {
  return VppEntry("vpp_lqr", VppDesign::kLqr,
                  "TSLIP VPP angle gamma = -K X, DLQR K of eqs. 11-12 (Sharbafi et al., VPPC-LQR)");
}

}  // namespace hopstab::control
