#include "control/apex_control.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlopt.hpp>

#include "common/cancel.hpp"
#include "common/errors.hpp"

namespace hopstab::control {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxInputs = 4;

struct Objective {
  const models::Model* inner;
  const Vec* s;
  const Vec* des;
  const ApexControlOptions* o;
  Vec u;
  int evals = 0;
  double best = kInf;
  Vec best_u, best_next;
};

double Evaluate(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free
  auto* ob = static_cast<Objective*>(data);
  // A stop request or the point's cap ends the search (caught below; common/cancel.hpp).
  if (cancel::Poll() != Outcome::kOk) throw nlopt::forced_stop();
  for (unsigned i = 0; i < n; ++i) ob->u[i] = x[i];
  ++ob->evals;
  models::MapResult r = ob->inner->Map(*ob->s, ob->u);
  double j = ob->o->fail_cost;
  if (r.status.ok()) {
    j = ApexCost(r.next, *ob->des, ob->o->scale);
    if (!(j == j)) j = ob->o->fail_cost;
  }
  if (j < ob->best && r.status.ok()) {
    ob->best = j;
    ob->best_u = ob->u;
    ob->best_next = r.next;
  }
  return j;
}
}  // namespace

MapView::MapView(const models::Model& plant, InnerMap which)
    : plant_(plant), which_(which), approx_(plant.AsApproximateStanceMap()) {
  if (which_ == InnerMap::kAuto) which_ = approx_ ? InnerMap::kApproximate : InnerMap::kPlant;
}

bool MapView::Supports(const models::Model& plant, InnerMap which) {
  if (which == InnerMap::kAuto || which == InnerMap::kPlant) return true;
  return plant.AsApproximateStanceMap() != nullptr;
}

models::MapResult MapView::Map(const Vec& s, const Vec& u, models::Trajectory* traj) const {
  const models::ApproximateStanceMap* a = approx_;
  switch (which_) {
    case InnerMap::kApproximate:
      if (a) return a->MapApproximate(s, u);
      break;
    case InnerMap::kNumerical:
      if (a) return a->MapNumerical(s, u, traj);
      break;
    default:
      break;
  }
  return plant_.Map(s, u, traj);
}

ParamTable ApexControlOptions::Table(const std::vector<models::Component>& state) {
  const ApexControlOptions d;
  ParamTable t;
  ParamSpec inner;
  inner.key = "inner_map";
  inner.unit = "";
  inner.doc =
      "map inside the optimiser: auto (approximate where the model has one, else the plant's), "
      "approximate, numerical (active SLIP), or the plant's own map";
  inner.choices = {"auto", "approximate", "numerical", "plant"};
  t.push_back(inner);
  for (int i = 1; i <= kMaxInputs; ++i) {
    const std::string n = "u" + std::to_string(i);
    t.push_back(
        ParamSpec::Real(n + "_min", "",
                        "lower bound of input " + std::to_string(i) +
                            " (model order, SI); -inf = model default (aslip: 85 deg, -l_c_max)")
            .Default(-kInf)
            .AtMost(kInf));
    t.push_back(
        ParamSpec::Real(n + "_max", "",
                        "upper bound of input " + std::to_string(i) +
                            " (model order, SI); +inf = model default (aslip: 170 deg, +l_c_max)")
            .Default(kInf)
            .AtMost(kInf));
  }
  for (const models::Component& c : state)
    t.push_back(ParamSpec::Real("scale_" + c.name, c.unit,
                                "eq. (14) scale of " + c.name +
                                    " (paper: l0 = 1 m for y, l0/tau = 1 m/s for xdot)")
                    .Default(1.0)
                    .Above(0));
  t.push_back(ParamSpec::Real(
                  "opt_xtol_rel", "1",
                  "Nelder-Mead: stop when the simplex moves the input by less than this (relative)")
                  .Default(d.xtol_rel)
                  .AtLeast(0));
  t.push_back(
      ParamSpec::Real("opt_ftol_abs", "1", "Nelder-Mead: stop when J changes by less than this [%]")
          .Default(d.ftol_abs)
          .AtLeast(0));
  t.push_back(ParamSpec::Real("opt_stop_cost", "1", "Nelder-Mead: stop as soon as J <= this [%]")
                  .Default(d.stop_cost)
                  .AtLeast(0));
  t.push_back(
      ParamSpec::Real("opt_max_evals", "1", "objective evaluations (inner map steps) per decision")
          .Default(double(d.max_evals))
          .AtLeast(1)
          .AtMost(1e9)
          .Integer());
  t.push_back(ParamSpec::Real("opt_init_step", "1",
                              "initial simplex step as a fraction of each input's bound range (or "
                              "of max(1, |u|) when unbounded)")
                  .Default(d.init_step)
                  .Above(0)
                  .AtMost(1));
  t.push_back(ParamSpec::Real("opt_fail_cost", "1", "J assigned to an inner step that fails [%]")
                  .Default(d.fail_cost)
                  .Above(0));
  t.push_back(
      ParamSpec::Real("opt_restarts", "1",
                      "restarts along the bound-box diagonal when no input gave a successful step")
          .Default(double(d.restarts))
          .AtLeast(0)
          .AtMost(1000)
          .Integer());
  t.push_back(ParamSpec::Real("opt_polish", "1",
                              "fresh-simplex restarts from the best point while J > opt_stop_cost "
                              "and they still lower J")
                  .Default(double(d.polish))
                  .AtLeast(0)
                  .AtMost(1000)
                  .Integer());
  ParamSpec start;
  start.key = "opt_start";
  start.unit = "";
  start.doc = "Nelder-Mead start: the model's nominal input, or the previous decision";
  start.choices = {"nominal", "previous"};
  t.push_back(start);
  return t;
}

ApexControlOptions ApexControlOptions::FromParams(const ParamSet& p, const models::Model& probe,
                                                  const std::string& file) {
  ApexControlOptions o;
  o.inner = static_cast<InnerMap>(int(p.Get("inner_map")));
  if (!MapView::Supports(probe, o.inner))
    throw ConfigError(file, "analysis.inner_map",
                      "model " + probe.Name() + " has only its own map; use auto or plant");
  const int ni = int(probe.Inputs().size());
  if (ni == 0 || ni > kMaxInputs)
    throw ConfigError(file, "analysis.controller",
                      "the apex controller needs 1.." + std::to_string(kMaxInputs) +
                          " model inputs, model " + probe.Name() + " has " + std::to_string(ni));
  probe.DefaultInputBounds(&o.lower, &o.upper);  // the model's box, then the job's keys
  for (int i = 0; i < ni; ++i) {
    const std::string n = "u" + std::to_string(i + 1);
    const double lo = p.Get(n + "_min"), hi = p.Get(n + "_max");
    if (std::isfinite(lo)) o.lower[i] = lo;
    if (std::isfinite(hi)) o.upper[i] = hi;
    if (!(o.lower[i] < o.upper[i]))
      throw ConfigError(file, "analysis." + n + "_max",
                        "must be > " + n + "_min (input " + probe.Inputs()[i].name + ")");
  }
  const auto& st = probe.State();
  o.scale.resize(st.size());
  for (size_t c = 0; c < st.size(); ++c) o.scale[c] = p.Get("scale_" + st[c].name);
  o.xtol_rel = p.Get("opt_xtol_rel");
  o.ftol_abs = p.Get("opt_ftol_abs");
  o.stop_cost = p.Get("opt_stop_cost");
  o.max_evals = int(p.Get("opt_max_evals"));
  o.init_step = p.Get("opt_init_step");
  o.fail_cost = p.Get("opt_fail_cost");
  o.restarts = int(p.Get("opt_restarts"));
  o.polish = int(p.Get("opt_polish"));
  o.warm_start = int(p.Get("opt_start")) == 1;
  return o;
}

double ApexCost(const Vec& s, const Vec& des, const Vec& scale) {
  return 100.0 * (s - des).cwiseQuotient(scale).norm();
}

namespace {
// One Nelder-Mead search from x (clamped into the box); evaluations accumulate in `ob`.
void Search(Objective& ob, std::vector<double> x, const ApexControlOptions& o) {
  const int n = int(x.size());
  std::vector<double> lo(n), hi(n), step(n);
  for (int i = 0; i < n; ++i) {
    lo[i] = o.lower[i];
    hi[i] = o.upper[i];
    x[i] = std::clamp(x[i], lo[i], hi[i]);
    const double range = hi[i] - lo[i];
    step[i] = o.init_step * (std::isfinite(range) ? range : std::max(1.0, std::abs(x[i])));
    // Keep the first simplex inside the box (NLopt would otherwise reflect it).
    if (x[i] + step[i] > hi[i]) step[i] = -step[i];
  }
  nlopt::opt opt(nlopt::LN_NELDERMEAD, unsigned(n));
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_min_objective(Evaluate, &ob);
  opt.set_xtol_rel(o.xtol_rel);
  opt.set_ftol_abs(o.ftol_abs);
  opt.set_stopval(o.stop_cost);
  opt.set_maxeval(std::max(1, o.max_evals - ob.evals));
  opt.set_initial_step(step);
  double f = 0;
  try {
    opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
    // The best point so far is kept by the objective.
  } catch (const nlopt::forced_stop&) {
  } catch (const std::runtime_error&) {
  }
}
}  // namespace

Status SolveApex(const models::Model& inner, const Vec& s, const Vec& des, const Vec& u0,
                 const ApexControlOptions& o, ApexSolution* out) {
  const int n = int(u0.size());
  Objective ob{&inner, &s, &des, &o, u0, 0, kInf, {}, {}};
  Search(ob, std::vector<double>(u0.data(), u0.data() + n), o);
  for (int j = 0; j < o.restarts && ob.best_u.size() == 0 && ob.evals < o.max_evals; ++j) {
    const double f = (j + 0.5) / o.restarts;
    std::vector<double> x(n);
    for (int i = 0; i < n; ++i)
      x[i] = std::isfinite(o.upper[i] - o.lower[i]) ? o.lower[i] + f * (o.upper[i] - o.lower[i])
                                                    : u0[i];
    Search(ob, x, o);
  }
  // Nelder-Mead can stall on a degenerate simplex: restart from the best point with a fresh
  // simplex while that still lowers J (classic remedy; bounded by max_evals).
  for (int j = 0;
       j < o.polish && ob.best_u.size() != 0 && ob.best > o.stop_cost && ob.evals < o.max_evals;
       ++j) {
    const double before = ob.best;
    Search(ob, std::vector<double>(ob.best_u.data(), ob.best_u.data() + n), o);
    if (!(ob.best < before - o.ftol_abs)) break;
  }
  out->evals = ob.evals;
  if (ob.best_u.size() == 0) {
    out->u = u0;
    for (int i = 0; i < n; ++i) out->u[i] = std::clamp(u0[i], o.lower[i], o.upper[i]);
    out->predicted.resize(0);
    out->cost = o.fail_cost;
    Status st = Status::Fail(Outcome::kOptimizerFailed,
                             "apex control: no input in the bounds gave a successful step");
    st.iterations = ob.evals;
    return st;
  }
  out->u = ob.best_u;
  out->predicted = ob.best_next;
  out->cost = ob.best;
  Status st = Status::Ok();
  st.iterations = ob.evals;
  st.residual = ob.best;
  return st;
}

ApexController::ApexController(ApexControlOptions o, Vec target, Vec sigma)
    : o_(std::move(o)), target_(std::move(target)), sigma_(std::move(sigma)) {}

ControllerState ApexController::Start(const models::Model& m, const Vec& s0) const {
  const int ns = int(s0.size()), ni = int(m.Inputs().size());
  ControllerState st;
  st.memory.resize(2 * ns + ni);
  const Vec t = target_.size() == ns ? target_ : s0;
  st.memory.head(ns) = t;
  st.memory.segment(ns, ns) = t;
  Vec u = m.NominalInput();
  for (int i = 0; i < ni; ++i) u[i] = std::clamp(u[i], o_.lower[i], o_.upper[i]);
  st.memory.tail(ni) = u;
  return st;
}

Status ApexController::Decide(const models::Model& m, const Vec& s, ControllerState& st, Vec* u,
                              DecisionInfo* info) const {
  const int ns = int(s.size()), ni = int(m.Inputs().size());
  if (st.memory.size() != 2 * ns + ni) st = Start(m, s);
  Vec des = st.memory.segment(ns, ns);
  if (sigma_.size() == ns) {
    // eqs. (15)-(16): s_des,n+1 = s_des,n - sigma (s_n - s_des,0)
    const Vec delta = s - st.memory.head(ns);
    des = des - sigma_.cwiseProduct(delta);
    st.memory.segment(ns, ns) = des;
  }
  const MapView inner(m, o_.inner);
  ApexSolution sol;
  const auto t0 = std::chrono::steady_clock::now();
  Status r = SolveApex(inner, s, des, st.memory.tail(ni), o_, &sol);
  const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
  *u = sol.u;
  if (r.ok() && o_.warm_start) st.memory.tail(ni) = sol.u;
  if (info) {
    info->iterations = sol.evals;
    info->cost = sol.cost;
    info->wall_seconds = dt.count();  // provenance only
  }
  return r;
}

}  // namespace hopstab::control
