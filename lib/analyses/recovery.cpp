#include "analyses/recovery.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "analyses/loop_history.hpp"
#include "common/errors.hpp"
#include "control/apex_control.hpp"
#include "control/closed_loop.hpp"
#include "control/controller_registry.hpp"

namespace hopstab::analyses {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kDefaultSteps = 20;
constexpr double kDefaultTolerance = 1.0;  // % (Fig. 15)

enum Perturbation { kTerrain = 0, kState = 1, kRough = 2 };

// A model seen as a function of one of its inputs, the others fixed (for the re-plan).
class OneInput : public models::Model {
 public:
  // Capabilities are not forwarded: this map is not the plant's.
  OneInput(const models::Model& m, models::Vec u, int i)
      : m_(m), u_(std::move(u)), i_(i), info_(m.Info()) {
    info_.inputs = {m.Inputs()[size_t(i)]};
    info_.capabilities = {};
  }
  const models::ModelInfo& Info() const override { return info_; }
  int HeightIndex() const override { return m_.HeightIndex(); }
  models::Vec NominalInput() const override { return u_.segment(i_, 1); }
  models::MapResult Map(const models::Vec& s, const models::Vec& v,
                        models::Trajectory* traj = nullptr) const override {
    models::Vec u = u_;
    u[i_] = v[0];
    return m_.Map(s, u, traj);
  }

 private:
  const models::Model& m_;
  models::Vec u_;
  int i_;
  models::ModelInfo info_;
};
enum Norm { kMax = 0, kEuclid = 1 };

ParamTable RecoveryKeys(const models::ModelEntry& e) {
  ParamTable t = StateKeys(e);
  ParamSpec pk;
  pk.key = "perturbation";
  pk.unit = "";
  pk.doc = "terrain (unforeseen ground-height step under the first step) or state (offset of s0)";
  pk.choices = {"terrain", "state", "rough"};
  t.push_back(pk);
  t.push_back(ParamSpec::Real("terrain_step", "m",
                              "ground-height change under the first step (> 0 rises, < 0 drops)")
                  .Default(0.0)
                  .AtMost(kInf));
  for (const models::Component& c : e.state())
    t.push_back(ParamSpec::Real("offset_" + c.name, c.unit,
                                "perturbation = state: offset of the apex-0 " + c.name)
                    .Default(0.0)
                    .AtMost(kInf));
  t.push_back(
      ParamSpec::Real(
          "rough_max", "m",
          "rough: ground-height change per step uniform in [-rough_max, rough_max] (seeded)")
          .Default(0.0)
          .AtLeast(0));
  t.push_back(ParamSpec::Real(
                  "estimate_error", "m",
                  "rough: error of the controller's height estimate, uniform in +-this (seeded)")
                  .Default(0.0)
                  .AtLeast(0));
  t.push_back(ParamSpec::Real("tolerance", "1",
                              "recovered when the error is within this many percent (Fig. 15: 1 %)")
                  .Default(kDefaultTolerance)
                  .Above(0));
  ParamSpec nk;
  nk.key = "error_norm";
  nk.unit = "";
  nk.doc = "max: every PE_c of eq. (13) within the tolerance; euclid: J of eq. (14)";
  nk.choices = {"max", "euclid"};
  t.push_back(nk);
  for (const models::Component& c : e.state())
    t.push_back(ParamSpec::Real("check_" + c.name, "1",
                                "1: PE_" + c.name +
                                    " counts in the recovery error; 0: ignored (e.g. a neutral "
                                    "component such as the TSLIP's apex height)")
                    .Default(1.0)
                    .AtLeast(0)
                    .AtMost(1)
                    .Integer());
  t.push_back(ParamSpec::Real("n_steps", "1", "step cap: apex-to-apex steps simulated")
                  .Default(double(kDefaultSteps))
                  .AtLeast(1)
                  .AtMost(100000)
                  .Integer());
  ParamSpec rp;
  rp.key = "replan";
  rp.unit = "";
  rp.doc =
      "terrain: re-choose input replan_input of the first step knowing the new ground (the l_c2 "
      "re-plan in the first half of stance, sec. VI-A)";
  rp.choices = {"off", "on"};
  t.push_back(rp);
  t.push_back(ParamSpec::Real("replan_input", "1",
                              "input (1-based, model order) the re-plan chooses (aslip: 3 = l_c2)")
                  .Default(3)
                  .AtLeast(1)
                  .AtMost(4)
                  .Integer());
  control::AppendKeys(t, control::ControllerKeys(e));
  control::AppendKeys(t, control::TargetKeys(e));  // the criterion's target ...
  control::AppendKeys(t, control::ScaleKeys(e));   // ... and its eq. (13) scales
  return t;
}
}  // namespace

RecoveryAnalysis::RecoveryAnalysis(const models::Model& probe, const ParamSet& base,
                                   const std::string& file) {
  (void)control::MakeController(base, probe, file);  // validates the controller for this model
  y_index_ = probe.HeightIndex();
  if (int(base.Get("perturbation")) != kState && y_index_ < 0)
    throw ConfigError(file, "analysis.perturbation",
                      "terrain needs a model with an apex height in its section state (model " +
                          probe.Name() + " has none)");
  bool any = false;
  for (const models::Component& c : probe.State()) any = any || base.Get("check_" + c.name) != 0;
  if (!any)
    throw ConfigError(file, "analysis.check_" + probe.State()[0].name,
                      "every check_<component> is 0: the recovery error would be empty");
  n_ = int(base.Get("n_steps"));
  const size_t na = size_t(n_) + 1, nd = size_t(n_);
  fields_.push_back({"steps_to_recover",
                     "1",
                     "first apex k >= 1 from which every apex up to the cap is within the "
                     "tolerance (NaN: not recovered)",
                     {}});
  fields_.push_back({"recovered", "1", "1 if recovered within the cap, else 0", {}});
  fields_.push_back({"n_valid", "1", "apices reached, the initial one included", {}});
  fields_.push_back({"error", "1", "error of apex k (error_norm of the PE_c) [%]", {na}, {"apex"}});
  fields_.push_back({"max_error", "1", "largest error over the apices reached [%]", {}});
  for (const models::Component& c : probe.State())
    fields_.push_back(
        {"pe_" + c.name, "1", "percentage error of " + c.name + " (eq. (13)) [%]", {na}, {"apex"}});
  AddComponentFields(fields_, probe.State(), "apex_",
                     "apex-by-apex (relative to the current ground): ", na, "apex");
  AddComponentFields(fields_, probe.Inputs(), "input_", "input used from apex k: ", nd, "step");
  fields_.push_back({"J_predicted", "1", "optimiser's J at decision k [%]", {nd}, {"step"}});
  fields_.push_back({"evaluations", "1", "objective evaluations at decision k", {nd}, {"step"}});
}

Status RecoveryAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  const ParamSet& p = ctx.params;
  const models::Vec base = InitialState(m, p);
  const models::Vec target = control::TargetApex(m, p, base);
  const models::Vec scale = control::Scales(m, p);
  const int ns = int(base.size()), ni = int(m.Inputs().size());
  const control::LoopController lc = control::MakeController(p, m, "", target);
  models::Vec s0 = base, offset = models::Vec::Zero(ns);
  const bool terrain = int(p.Get("perturbation")) == kTerrain;
  const bool rough = int(p.Get("perturbation")) == kRough;
  control::StepDisturbance dist;
  if (rough) {
    std::seed_seq seq{std::uint32_t(ctx.seed), std::uint32_t(ctx.seed >> 32),
                      std::uint32_t(ctx.point_index), std::uint32_t(ctx.point_index >> 32)};
    std::mt19937_64 rng(seq);
    auto u01 = [&rng] { return double(rng() >> 11) * 0x1.0p-53; };  // portable [0, 1)
    const double a = p.Get("rough_max"), e = p.Get("estimate_error");
    for (int k = 0; k < n_; ++k) {
      const double dh = a * (2 * u01() - 1), err = e * (2 * u01() - 1);
      models::Vec act = models::Vec::Zero(ns), bel = models::Vec::Zero(ns);
      act[y_index_] = -dh;
      bel[y_index_] = -(dh + err);
      dist.actual.push_back(act);
      dist.believed.push_back(bel);
    }
  } else if (terrain) {
    offset[y_index_] = -p.Get("terrain_step");
  } else {
    for (int c = 0; c < ns; ++c) s0[c] += p.Get("offset_" + m.State()[c].name);
  }
  control::ClosedLoopOptions o;
  o.n_steps = n_;
  o.first_offset = terrain ? &offset : nullptr;
  o.per_step = rough ? &dist : nullptr;
  o.record_decisions = true;
  o.desired = lc.desired;
  const int ri = int(p.Get("replan_input")) - 1;
  if ((terrain || rough) && lc.get() && int(p.Get("replan")) == 1 && ri < ni) {
    o.replan = [&](const models::Vec& s_true, models::Vec& u) {
      // Only input ri is free: the flight and the first half of stance (theta_td, l_c1) are
      // already under way. For the active SLIP l_c2 acts only after the bottom of the stance,
      // so choosing it from the true apex is the same as re-planning during the first half.
      const control::ApexControlOptions ao = control::ApexControlOptions::FromParams(p, m, "");
      const control::MapView inner(m, ao.inner);
      const OneInput view(inner, u, ri);
      control::ApexControlOptions o1 = ao;
      o1.lower = ao.lower.segment(ri, 1);
      o1.upper = ao.upper.segment(ri, 1);
      control::ApexSolution sol;
      if (control::SolveApex(view, s_true, target, u.segment(ri, 1), o1, &sol).ok())
        u[ri] = sol.u[0];
    };
  }
  const control::ClosedLoopRun run = control::RunClosedLoop(m, lc.get(), s0, o);
  const double tol = p.Get("tolerance");
  const bool euclid = int(p.Get("error_norm")) == kEuclid;
  models::Vec check(ns);
  for (int c = 0; c < ns; ++c) check[c] = p.Get("check_" + m.State()[c].name) != 0 ? 1.0 : 0.0;
  const size_t na = size_t(n_) + 1, nd = size_t(n_), nv = run.apex.size();
  std::vector<double> err(nv);
  std::vector<models::Vec> pe(nv);
  for (size_t k = 0; k < nv; ++k) {
    pe[k] = 100.0 * (run.apex[k] - target).cwiseQuotient(scale).cwiseAbs();
    // Unchecked components count as 0 (PE_c >= 0, so 0 never wins the max).
    const models::Vec counted = (check.array() > 0).select(pe[k], 0.0);
    err[k] = euclid ? counted.norm() : counted.maxCoeff();
  }
  double steps = kNaN;
  if (run.status.ok()) {
    int k = int(nv) - 1;
    while (k >= 1 && err[k] <= tol) --k;
    if (k + 1 <= int(nv) - 1) steps = k + 1;
  }
  FieldWriter w(fields_, out);
  w.Scalar(steps);
  w.Scalar(steps == steps ? 1.0 : 0.0);
  w.Scalar(double(nv));
  w.Series(err, na);
  w.Scalar(*std::max_element(err.begin(), err.end()));
  w.Components(pe, size_t(ns), na);
  w.Components(run.apex, size_t(ns), na);
  w.Components(run.inputs, size_t(ni), nd);
  w.Series(run.cost, nd);
  w.Series(run.iterations, nd);
  w.Done();
  return run.status;
}

AnalysisEntry RecoveryAnalysis::Entry() {
  return {"recovery",
          "steps a controller needs to return within a tolerance of the initial apex after a "
          "terrain-height step or a state offset, with the error history",
          RecoveryKeys,
          [](const ParamSet& base, const models::Model& probe, const std::string& file) {
            return std::unique_ptr<Analysis>(new RecoveryAnalysis(probe, base, file));
          }};
}

}  // namespace hopstab::analyses
