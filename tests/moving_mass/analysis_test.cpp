// The trajopt and trajopt_stability analyses through the Analysis interface, on small meshes.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "packages/moving_mass/moving_mass.hpp"
#include "packages/moving_mass/trajopt.hpp"
#include "packages/registry.hpp"

namespace hopstab::analyses {
namespace {

ParamSet Resolve(const AnalysisEntry& e, const models::ModelEntry& me,
                 const std::map<std::string, double>& given) {
  return ParamSet::Resolve(e.params(me), given, "", "analysis");
}

// A model with the parameter values and options it was built from (a package's own
// analyses rebuild their concrete model from these, as in a job).
struct Built {
  ParamSet params;
  hybrid::IntegratorOptions options;
  std::unique_ptr<models::Model> model;
  const models::Model& operator*() const { return *model; }
  PointContext Context(const ParamSet& analysis) const {
    return {*model, analysis, 0, 1, &params, &options};
  }
};

Built MakeModel(int springs, double pd_kp = 0, double pd_kd = 0) {
  const models::ModelEntry* me = packages::FindModel("moving_mass");
  std::map<std::string, double> g = {{"springs", springs}};
  if (pd_kp > 0) g["pd_kp"] = pd_kp;
  if (pd_kd > 0) g["pd_kd"] = pd_kd;
  Built b;
  b.options.rtol = b.options.atol = 1e-11;
  b.options.max_step = 1e-3;
  b.params = ParamSet::Resolve(me->params, g, "", "model");
  b.model = me->make(b.params, b.options, "");
  return b;
}

std::map<std::string, const double*> Fields(const Analysis& a, const std::vector<double>& out) {
  std::map<std::string, const double*> f;
  size_t o = 0;
  for (const FieldSpec& s : a.Fields()) {
    f[s.name] = out.data() + o;
    o += s.size();
  }
  return f;
}

TEST(TrajoptAnalysis, WarmStartedClearancesAndEfficiencies) {
  const AnalysisEntry* e = packages::FindAnalysis("trajopt");
  ASSERT_NE(e, nullptr);
  const models::ModelEntry* me = packages::FindModel("moving_mass");
  const ParamSet p = Resolve(*e, *me,
                             {{"h_f_first", 0.2},
                              {"h_f_last", 0.3},
                              {"n_clearances", 2},
                              {"n_flight", 20},
                              {"n_stance", 12}});
  std::map<int, std::map<std::string, std::vector<double>>> res;
  for (int springs : {1, 2}) {
    const auto m = MakeModel(springs);
    const auto a = e->make(p, *m, "");
    size_t n = 0;
    for (const FieldSpec& s : a->Fields()) n += s.size();
    std::vector<double> out(n, std::nan(""));
    const Status st = a->Run(m.Context(p), out.data());
    ASSERT_TRUE(st.ok()) << st.message;
    const auto f = Fields(*a, out);
    for (int c = 0; c < 2; ++c) {
      for (const char* k : {"f_max", "e_mech", "e_elec", "e_passive", "eta_mech", "eta_elec"})
        res[springs][k].push_back(f.at(k)[c]);
      // The electrical energy includes the copper loss: more than the mechanical.
      EXPECT_GT(f.at("e_elec")[c], f.at("e_mech")[c]);
      EXPECT_GT(f.at("e_passive")[c], 0.0);
      EXPECT_LT(std::fabs(f.at("apex_error")[c]), 1e-3);
    }
    EXPECT_LT(res[springs]["f_max"][0], res[springs]["f_max"][1]);  // higher hop, more force
  }
  for (int c = 0; c < 2; ++c) {
    std::printf("h_f %.1f: F_max %.1f vs %.1f N, eta_mech %.2f vs %.2f, eta_elec %.2f vs %.2f\n",
                0.2 + 0.1 * c, res[1]["f_max"][c], res[2]["f_max"][c], res[1]["eta_mech"][c],
                res[2]["eta_mech"][c], res[1]["eta_elec"][c], res[2]["eta_elec"][c]);
    // The paper's ordering (Table I): the parallel spring needs less force and is more
    // efficient.
    EXPECT_LT(res[2]["f_max"][c], res[1]["f_max"][c]);
    EXPECT_GT(res[2]["eta_mech"][c], res[1]["eta_mech"][c]);
    EXPECT_GT(res[2]["eta_elec"][c], res[1]["eta_elec"][c]);
  }
}

TEST(TrajoptStabilityAnalysis, OpenLoopVerdictsAtPoint3m) {
  const AnalysisEntry* e = packages::FindAnalysis("trajopt_stability");
  ASSERT_NE(e, nullptr);
  const models::ModelEntry* me = packages::FindModel("moving_mass");
  const ParamSet p = Resolve(*e, *me, {{"h_f", 0.3}, {"n_hops", 5}, {"newton_tol", 1e-9}});
  std::map<int, double> lam, stable;
  struct Case {
    int springs;
    double kp, kd;
  };
  int idx = 0;
  for (const Case& c : {Case{1, 0, 0}, Case{1, 2000, 15}, Case{2, 0, 0}}) {
    const auto m = MakeModel(c.springs, c.kp, c.kd);
    const auto a = e->make(p, *m, "");
    size_t n = 0;
    for (const FieldSpec& s : a->Fields()) n += s.size();
    std::vector<double> out(n, std::nan(""));
    const Status st = a->Run(m.Context(p), out.data());
    const auto f = Fields(*a, out);
    std::printf(
        "springs %d PD %g/%g: %s lambda_max %.3f eig %.3f%+.3fi %.3f%+.3fi %.3f "
        "drift %.2g\n",
        c.springs, c.kp, c.kd, st.message.c_str(), *f.at("lambda_max"), f.at("eig_eff_re")[0],
        f.at("eig_eff_im")[0], f.at("eig_eff_re")[1], f.at("eig_eff_im")[1], f.at("eig_eff_re")[2],
        *f.at("apex_drift"));
    ASSERT_TRUE(st.ok()) << st.message;
    stable[idx] = *f.at("stable");
    lam[idx++] = *f.at("lambda_max");
  }
  // The paper's verdicts (sec. III-B): the single spring is unstable open loop (an eigenvalue
  // outside the unit circle: the paper's 1.711; beside it the neutral mover position has
  // lambda = 1 exactly), PD on y stabilises it, the double spring is stable without feedback.
  EXPECT_GT(lam[0], 1.0 + 1e-3);
  EXPECT_EQ(stable[0], 0.0);
  EXPECT_LT(lam[1], 1.0);
  EXPECT_EQ(stable[1], 1.0);
  EXPECT_LT(lam[2], 1.0);
  EXPECT_EQ(stable[2], 1.0);
}

}  // namespace
}  // namespace hopstab::analyses
