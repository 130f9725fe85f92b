// The controller registry: which controllers each model offers through the `controller` key of
// the four closed-loop analyses, and that every analysis table declares each key once.
#include "control/controller_registry.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "analyses/analysis.hpp"
#include "common/errors.hpp"
#include "models/registry.hpp"
#include "packages/registry.hpp"

namespace hopstab::control {
namespace {

const char* kLoopAnalyses[] = {"response", "robustness", "convergence", "recovery"};

std::vector<std::string> Choices(const std::string& analysis, const std::string& model) {
  const ParamTable t = packages::FindAnalysis(analysis)->params(*packages::FindModel(model));
  const ParamSpec* c = FindParam(t, "controller");
  return c ? c->choices : std::vector<std::string>{};
}

TEST(ControllerRegistry, EveryLoopAnalysisOffersTheModelsControllers) {
  const std::vector<std::string> tslip = {"none", "vpp_deadbeat", "vpp_lqr", "apex", "adaptive"};
  const std::vector<std::string> aslip = {"none", "apex", "adaptive"};
  for (const char* a : kLoopAnalyses) {
    EXPECT_EQ(Choices(a, "tslip"), tslip) << a;
    EXPECT_EQ(Choices(a, "aslip"), aslip) << a;
  }
}

TEST(ControllerRegistry, TablesDeclareEachKeyOnce) {
  for (const models::ModelEntry& m : packages::Models())
    for (const char* a : kLoopAnalyses) {
      std::set<std::string> seen;
      for (const ParamSpec& p : packages::FindAnalysis(a)->params(m))
        EXPECT_TRUE(seen.insert(p.key).second) << a << " on " << m.name() << ": " << p.key;
      // The union holds the keys of every controller the model offers.
      for (const ControllerEntry* c : ControllersFor(*m.info))
        for (const ParamSpec& p : c->params(m)) EXPECT_TRUE(seen.count(p.key)) << p.key;
    }
}

TEST(ControllerRegistry, VppControllersAreTslipOnly) {
  ASSERT_NE(FindController("vpp_deadbeat"), nullptr);
  // From the declared capabilities: the VPP gains need vpp_posture (tslip only), the apex
  // controllers any model with an input (not moving_mass).
  EXPECT_TRUE(FindController("vpp_lqr")->Applies(*packages::FindModel("tslip")));
  EXPECT_FALSE(FindController("vpp_lqr")->Applies(*packages::FindModel("aslip")));
  EXPECT_TRUE(FindController("adaptive")->Applies(*packages::FindModel("aslip")));
  EXPECT_TRUE(FindController("apex")->Applies(*packages::FindModel("tslip")));
  EXPECT_FALSE(FindController("apex")->Applies(*packages::FindModel("moving_mass")));
  // A VPP controller is not a valid word for the aslip's `controller` key.
  const models::ModelEntry& e = *packages::FindModel("aslip");
  const ParamTable t = packages::FindAnalysis("recovery")->params(e);
  EXPECT_THROW(ParamSet::Resolve(t, {{"controller", 3}}, "test", "analysis"), ConfigError);
}

TEST(ControllerRegistry, MakeBuildsTheChosenEntry) {
  const models::ModelEntry& e = *packages::FindModel("tslip");
  hybrid::IntegratorOptions io;
  const auto m = e.make(
      ParamSet::Resolve(e.params, {{"k_tilde", 20}, {"mu", 0.5}, {"r_vpp", 0.01}}, "test", "model"),
      io, "test");
  const ParamTable t = packages::FindAnalysis("convergence")->params(e);
  for (int k = 0; k < 5; ++k) {
    const LoopController lc = MakeController(ParamSet::Resolve(t,
                                                               {{"controller", k},
                                                                {"y", 1.125},
                                                                {"phi", 1.5707963267948966},
                                                                {"xdot", 0},
                                                                {"phidot", 0}},
                                                               "test", "analysis"),
                                             *m, "test");
    EXPECT_EQ(lc.get() != nullptr, k > 0);
    if (k > 0) {
      EXPECT_EQ(lc.entry->name, Choices("convergence", "tslip")[size_t(k)]);
    }
    EXPECT_EQ(bool(lc.desired), k >= 3);  // the apex controllers have a desired apex
  }
}

}  // namespace
}  // namespace hopstab::control
