#include "packages/moving_mass/trajopt.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/errors.hpp"
#include "packages/moving_mass/moving_mass.hpp"
#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"

namespace hopstab::analyses {
namespace {
using models::MovingMass;
using models::MovingMassModel;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The package's own analyses rebuild their concrete model from the point's parameters and
// integrator options (the values the runner built ctx.model from), so nothing casts; the
// package registry pairs them with moving_mass only.
std::unique_ptr<MovingMassModel> Rebuild(const PointContext& ctx) {
  if (!ctx.model_params || !ctx.integrator) return nullptr;
  return std::make_unique<MovingMassModel>(
      models::MovingMassParams::FromParams(*ctx.model_params, ""), *ctx.integrator);
}

// Checked field access by name: w("f")[i] throws past the field's end.
class Writer {
 public:
  explicit Writer(const PointOutput& out) : out_(out) {}
  FieldSpan operator()(const std::string& name) const { return out_[name]; }

 private:
  const PointOutput& out_;
};

MovingMass::Vec6 Full(const models::Vec& s) {
  MovingMass::Vec6 x;
  x << s[0], s[1], s[3], 0.0, s[2], s[4];
  return x;
}

// Apex energy lost in one hop without actuator force, from clearance h_f.
Status PassiveLoss(const MovingMassModel& m, double h_f, double* loss) {
  models::MovingMassParams p = m.params();
  p.pd_kp = p.pd_kd = 0.0;
  p.mover_locked = p.springs == 1;  // single spring: the mover rests on an end stop
  // A reference energy: the passive hop ignores the solid limit of the lower spring (the
  // single spring's locked hop reaches it from about 0.45 m with the stand-in parameters).
  p.delta_solid = std::numeric_limits<double>::max();
  const auto pm = m.WithParams(p);
  const auto passive = pm->With(nullptr);
  models::Vec s = models::Vec::Zero(5);
  s[0] = p.l_b + h_f;
  s[1] = p.springs == 1 ? 0.5 * p.y_max : 0.0;
  const models::MapResult r = passive->Map(s, models::Vec(0));
  if (!r.status.ok()) return r.status;
  *loss = m.mm().Energy(Full(s)) - m.mm().Energy(Full(r.next));
  return Status::Ok();
}

ParamTable WithTrajOpt(ParamTable t) {
  for (const ParamSpec& p : control::TrajOptOptions::Table()) t.push_back(p);
  return t;
}
}  // namespace

TrajoptAnalysis::TrajoptAnalysis(const ParamSet& base, const control::TrajOptOptions& opt)
    : opt_(opt) {
  n_h_ = size_t(base.Get("n_clearances"));
  n_pts_ = 2 * (2 * opt.n_flight + 1) + 2 * (2 * opt.n_stance + 1);
  const size_t n = n_h_, S = n_pts_, P = kMaxPhases;
  fields_ = {
      {"h_f", "m", "foot clearance at apex", {n}},
      {"opt_status", "1", "outcome code of each clearance (0 = ok)", {n}},
      {"iterations", "1", "IPOPT iterations", {n}},
      {"max_violation", "1", "largest constraint violation of the solution", {n}},
      {"cost", "N^2 s", "int u^2 dt (eq. 8)", {n}},
      {"f_max", "N", "peak |u|", {n}},
      {"e_mech", "J", "E_MECH = int |u y'| dt (eq. 9)", {n}},
      {"e_elec", "J", "E_ELEC = int |u y' + u^2/K_m^2| dt (eq. 10)", {n}},
      {"act_work", "J", "net actuator work int u y' dt (= the hop's losses)", {n}},
      {"e_passive", "J", "apex energy lost in a hop with u = 0", {n}},
      {"eta_mech", "1", "e_passive / e_mech", {n}},
      {"eta_elec", "1", "e_passive / e_elec", {n}},
      {"hop_time", "s", "apex to apex", {n}},
      {"actuation_time", "s", "time on the ground with the mover free (D3)", {n}},
      {"phase_T", "s", "phase durations in cycle order (NaN: no such phase)", {n, P}},
      {"phase_domain", "1", "domain of each phase (1..4 = D1..D4)", {n, P}},
      {"apex_error", "m", "simulated apex z_b (force played back) minus the optimiser's", {n}},
      {"traj_count", "1", "valid trajectory samples", {n}},
      {"traj_t", "s", "time from apex of each collocation point", {n, S}},
      {"traj_q", "m", "z_b, y, delta", {n, S, 3}},
      {"traj_qd", "m/s", "zb', y', delta'", {n, S, 3}},
      {"traj_u", "N", "actuator force", {n, S}},
      {"traj_domain", "1", "domain (1..4)", {n, S}},
  };
}

Status TrajoptAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const std::unique_ptr<MovingMassModel> model = Rebuild(ctx);
  if (!model) return Status::Fail(Outcome::kInvalidPoint, "needs the point's model parameters");
  const MovingMassModel& m = *model;
  const Writer w(out);
  const double h0 = ctx.params.Get("h_f_first"), h1 = ctx.params.Get("h_f_last");
  Status first_fail = Status::Ok();
  control::OptimalHop prev;
  for (size_t c = 0; c < n_h_; ++c) {
    const double h = n_h_ == 1 ? h0 : h0 + (h1 - h0) * double(c) / double(n_h_ - 1);
    w("h_f")[c] = h;
    const control::OptimalHop hop =
        control::SolveOptimalHop(m, h, opt_, c > 0 && prev.status.ok() ? &prev : nullptr);
    w("opt_status")[c] = double(int(hop.status.code));
    w("iterations")[c] = hop.iterations;
    w("max_violation")[c] = hop.max_violation;
    if (!hop.status.ok()) {
      if (first_fail.ok()) first_fail = hop.status;
      prev = hop;
      continue;
    }
    prev = hop;
    const control::HopMetrics hm = control::Evaluate(m.mm(), hop);
    w("cost")[c] = hm.cost;
    w("f_max")[c] = hm.f_max;
    w("e_mech")[c] = hm.e_mech;
    w("e_elec")[c] = hm.e_elec;
    w("act_work")[c] = hm.act_work;
    w("hop_time")[c] = hm.hop_time;
    w("actuation_time")[c] = hm.actuation_time;
    double loss = 0.0;
    const Status ps = PassiveLoss(m, h, &loss);
    if (ps.ok()) {
      w("e_passive")[c] = loss;
      w("eta_mech")[c] = loss / hm.e_mech;
      w("eta_elec")[c] = loss / hm.e_elec;
    } else if (first_fail.ok()) {
      first_fail = ps;
    }
    for (size_t p = 0; p < hop.phases.size(); ++p) {
      w("phase_T")[c * kMaxPhases + p] = hop.phases[p].T;
      w("phase_domain")[c * kMaxPhases + p] = hop.phases[p].domain + 1;
    }
    // Play the force back from the optimiser's apex (no PD: the open-loop check).
    models::MovingMassParams pp = m.params();
    pp.pd_kp = pp.pd_kd = 0.0;
    const auto played =
        m.WithParams(pp)->With(std::make_shared<models::Playback>(control::MakePlayback(hop)));
    const models::Vec s0 = control::ApexSection(hop);
    const models::MapResult r = played->Map(s0, models::Vec(0));
    if (r.status.ok()) w("apex_error")[c] = r.next[0] - s0[0];
    size_t k = 0;
    double t0 = 0.0;
    for (const control::HopPhase& ph : hop.phases) {
      for (int i = 0; i <= 2 * ph.n && k < n_pts_; ++i, ++k) {
        w("traj_t")[c * n_pts_ + k] = t0 + ph.T * i / (2.0 * ph.n);
        for (int j = 0; j < 3; ++j) {
          w("traj_q")[(c * n_pts_ + k) * 3 + j] = ph.x[i][j];
          w("traj_qd")[(c * n_pts_ + k) * 3 + j] = ph.x[i][3 + j];
        }
        w("traj_u")[c * n_pts_ + k] = ph.u[i];
        w("traj_domain")[c * n_pts_ + k] = ph.domain + 1;
      }
      t0 += ph.T;
    }
    w("traj_count")[c] = double(k);
  }
  return first_fail;
}

AnalysisEntry TrajoptAnalysis::Entry() {
  return {"trajopt",
          "optimal hops (min int u^2, IPOPT) over a list of clearances, warm-started in order "
          "(moving_mass)",
          [](const models::ModelEntry&) {
            ParamTable t = {
                ParamSpec::Real("h_f_first", "m", "first foot clearance").Default(0.1).Above(0),
                ParamSpec::Real("h_f_last", "m", "last foot clearance").Default(0.5).Above(0),
                ParamSpec::Real("n_clearances", "1",
                                "clearances, linspace(h_f_first, h_f_last, n); fixes the field "
                                "shapes (not a grid axis)")
                    .Default(5)
                    .AtLeast(1)
                    .AtMost(1000)
                    .Integer(),
            };
            return WithTrajOpt(t);
          },
          [](const ParamSet& base, const models::Model&, const std::string&) {
            return std::unique_ptr<Analysis>(
                new TrajoptAnalysis(base, control::TrajOptOptions::FromParams(base)));
          }};
}

TrajoptStabilityAnalysis::TrajoptStabilityAnalysis(const ParamSet& base,
                                                   const control::TrajOptOptions& opt,
                                                   const poincare::NewtonOptions& newton)
    : opt_(opt), newton_(newton) {
  n_hops_ = size_t(base.Get("n_hops"));
  const size_t n = 5;
  fields_ = {
      {"h_f", "m", "foot clearance of the optimal hop", {}},
      {"opt_status", "1", "outcome code of the optimisation", {}},
      {"cost", "N^2 s", "int u^2 dt", {}},
      {"f_max", "N", "peak |u|", {}},
      {"apex_drift",
       "m",
       "max |F(s_opt) - s_opt|: the played-back hop from the optimiser's apex",
       {}},
      {"fp",
       "1",
       "fixed point [z_b m, y m, y' m/s, delta m, delta' m/s] (s_opt if Newton failed)",
       {n}},
      {"newton_iterations", "1", "Newton iterations", {}},
      {"residual", "1", "max |F(s*) - s*| (all components)", {}},
      {"newton_converged", "1", "1 if Newton converged, 0 if the last iterate was used", {}},
      {"jacobian", "1", "apex-map Jacobian dF/ds at s* (row-major)", {n, n}},
      {"eig_re", "1", "eigenvalues, real part (by decreasing modulus)", {n}},
      {"eig_im", "1", "eigenvalues, imaginary part", {n}},
      {"reduced", "1", "1: y is neutral (single spring, no PD) and dropped from the map", {}},
      {"eig_eff_re", "1", "eigenvalues of the (reduced) map, real part (NaN padded)", {n}},
      {"eig_eff_im", "1", "eigenvalues of the (reduced) map, imaginary part", {n}},
      {"lambda_max", "1", "largest |eigenvalue| of the apex map", {}},
      {"lambda_max_reduced",
       "1",
       "largest |eigenvalue| of the reduced map (y dropped if neutral)",
       {}},
      {"stable", "1", "1 if lambda_max < 1 - stability_margin", {}},
      {"history_dz", "m", "apex z_b minus z_b* over the hops after the perturbation", {n_hops_}},
      {"history_count", "1", "hops completed", {}},
  };
}

Status TrajoptStabilityAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const std::unique_ptr<MovingMassModel> model = Rebuild(ctx);
  if (!model) return Status::Fail(Outcome::kInvalidPoint, "needs the point's model parameters");
  const MovingMassModel& m = *model;
  const Writer w(out);
  const double h = ctx.params.Get("h_f");
  *w("h_f") = h;
  const control::OptimalHop hop = control::SolveOptimalHop(m, h, opt_);
  *w("opt_status") = double(int(hop.status.code));
  if (!hop.status.ok()) return hop.status;
  const control::HopMetrics hm = control::Evaluate(m.mm(), hop);
  *w("cost") = hm.cost;
  *w("f_max") = hm.f_max;
  const auto played = m.With(std::make_shared<models::Playback>(control::MakePlayback(hop)));
  const models::Vec s0 = control::ApexSection(hop);
  const models::Vec u(0);
  const models::MapResult r0 = played->Map(s0, u);
  if (!r0.status.ok()) return r0.status;
  *w("apex_drift") = (r0.next - s0).cwiseAbs().maxCoeff();
  // Single spring without PD: nothing depends on the mover's position y (k_p = 0, the force is
  // a function of time), so y is a neutral direction: column y of the Jacobian is e_y
  // (eigenvalue exactly 1; the fixed points form a line). Pin y in the fixed-point search;
  // report lambda_max of the full map (which includes that 1: not asymptotically stable) and
  // of the reduced map (row and column y removed).
  const bool neutral_y = m.params().springs == 1 && m.params().pd_kp == 0.0;
  std::vector<int> pinned;
  if (neutral_y) pinned.push_back(MovingMassModel::kSY);
  *w("reduced") = neutral_y ? 1.0 : 0.0;
  const poincare::FixedPointResult fp = poincare::FindFixedPoint(*played, s0, u, pinned, newton_);
  for (int i = 0; i < 5; ++i) w("fp")[i] = fp.s[i];
  *w("newton_iterations") = fp.iterations;
  *w("residual") = fp.residual;
  *w("newton_converged") = fp.status.ok() ? 1.0 : 0.0;
  // Newton may stall (the neutral single spring, whose iterates run into a non-smooth part of
  // the map). The Jacobian is then taken at the optimiser's own apex s_opt, when its
  // apex_drift is within fallback_residual; newton_converged = 0 says so.
  models::Vec s_lin = fp.s;
  if (!fp.status.ok()) {
    if (fp.status.code != Outcome::kNoConvergence ||
        *w("apex_drift") > ctx.params.Get("fallback_residual"))
      return fp.status;
    s_lin = s0;
    for (int i = 0; i < 5; ++i) w("fp")[i] = s0[i];
    *w("residual") = *w("apex_drift");
  }
  const poincare::JacobianResult jr = poincare::MapJacobian(*played, s_lin, u, newton_.fd_step);
  if (!jr.status.ok()) return jr.status;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) w("jacobian")[5 * i + j] = jr.A(i, j);
  const poincare::Spectrum full = poincare::ComputeSpectrum(jr.A, {});
  for (int i = 0; i < 5; ++i) {
    w("eig_re")[i] = full.all[i].real();
    w("eig_im")[i] = full.all[i].imag();
  }
  models::Mat Ar = jr.A;
  if (neutral_y) {
    std::vector<int> keep;
    for (int i = 0; i < 5; ++i)
      if (i != MovingMassModel::kSY) keep.push_back(i);
    Ar.resize(4, 4);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) Ar(i, j) = jr.A(keep[i], keep[j]);
  }
  const poincare::Spectrum sp = poincare::ComputeSpectrum(Ar, {});
  for (int i = 0; i < int(sp.all.size()); ++i) {
    w("eig_eff_re")[i] = sp.all[i].real();
    w("eig_eff_im")[i] = sp.all[i].imag();
  }
  *w("lambda_max") = full.lambda_max;
  *w("lambda_max_reduced") = sp.lambda_max;
  // The verdict is the eigenvalues' (sec. III-B: stable when every |lambda| < 1), of the full
  // map: a neutral y contributes its eigenvalue 1 and is then not asymptotically stable, and a
  // real unstable mode shows whatever the structure.
  *w("stable") = full.lambda_max < 1.0 - newton_.stability_margin ? 1.0 : 0.0;
  models::Vec s = s_lin;
  s[0] += ctx.params.Get("perturb_z");
  size_t k = 0;
  for (; k < n_hops_; ++k) {
    const models::MapResult r = played->Map(s, u);
    if (!r.status.ok()) break;
    s = r.next;
    w("history_dz")[k] = s[0] - s_lin[0];
  }
  *w("history_count") = double(k);
  return Status::Ok();
}

AnalysisEntry TrajoptStabilityAnalysis::Entry() {
  return {
      "trajopt_stability",
      "optimal hop, open-loop playback with time reset (optional PD on y), apex-map "
      "eigenvalues (moving_mass)",
      [](const models::ModelEntry&) {
        ParamTable t = {
            ParamSpec::Real("h_f", "m", "foot clearance").Default(0.3).Above(0),
            ParamSpec::Real("n_hops", "1", "hops of the perturbed history")
                .Default(20)
                .AtLeast(0)
                .AtMost(10000)
                .Integer(),
            ParamSpec::Real("perturb_z", "m", "apex height perturbation of the history")
                .Default(0.005)
                .AtMost(kInf),
            ParamSpec::Real(
                "fallback_residual", "1",
                "if Newton stalls, linearise at the optimiser's apex if its drift is below this")
                .Default(0.01)
                .AtLeast(0),
        };
        t = WithTrajOpt(t);
        for (const ParamSpec& p : poincare::NewtonOptions::Table()) t.push_back(p);
        return t;
      },
      [](const ParamSet& base, const models::Model&, const std::string&) {
        return std::unique_ptr<Analysis>(
            new TrajoptStabilityAnalysis(base, control::TrajOptOptions::FromParams(base),
                                         poincare::NewtonOptions::FromParams(base)));
      }};
}

}  // namespace hopstab::analyses
