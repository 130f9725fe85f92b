#include "analyses/stability_analysis.hpp"

#include <algorithm>

#include "common/errors.hpp"
#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"

namespace hopstab::analyses {
namespace {
// The [analysis] key `pin`: index 0 = the model's own choice, i + 1 = state component i.
std::vector<int> Pinned(const models::Model& m, double pin) {
  if (pin == 0.0) return m.DefaultPinned();
  return {int(pin) - 1};
}

std::string Names(const models::Model& m, const std::vector<int>& idx) {
  std::string s;
  for (int i : idx) s += (s.empty() ? "" : ", ") + m.State()[size_t(i)].name;
  return s.empty() ? "none" : s;
}

// A pin is valid when the pinned components are transversal to the map's neutral
// directions: with one neutral left vector w (the gradient of a conserved quantity, or a
// neutral coordinate), holding s_i fixed and solving F(s) = s on the others determines the
// fixed point iff w_i != 0 (then F_i = s_i follows from the conserved quantity). w_i is a
// structural zero where it vanishes (tslip's w = e_y; slip's w = (g, xdot) at xdot = 0), so
// the test is exact. Throws ConfigError naming the components that qualify.
void CheckPin(const models::Model& probe, const ParamSet& base, const std::string& file) {
  const double pin = base.Get("pin");
  if (pin == 0.0) return;
  const size_t k = probe.DefaultPinned().size();
  const std::string chosen = probe.State()[size_t(pin) - 1].name;
  if (k != 1)
    throw ConfigError(file, "analysis.pin",
                      "pin = " + chosen + ": model " + probe.Name() + " has " + std::to_string(k) +
                          " neutral directions, its fixed points pin {" +
                          Names(probe, probe.DefaultPinned()) + "}; use pin = default");
  const models::Vec s0 = InitialState(probe, base);
  const std::vector<models::Vec> w = probe.NeutralLeftVectors(s0, probe.NominalInput());
  std::vector<int> ok;
  for (int i = 0; i < int(s0.size()); ++i)
    if (!w.empty() && w[0][i] != 0.0) ok.push_back(i);
  const int idx = int(pin) - 1;
  if (std::find(ok.begin(), ok.end(), idx) == ok.end())
    throw ConfigError(file, "analysis.pin",
                      "pin = " + chosen + " does not fix the neutral direction of model " +
                          probe.Name() + " at the [analysis] state; allowed: default, " +
                          Names(probe, ok));
}
}  // namespace

StabilityAnalysis::StabilityAnalysis(const models::Model& probe, const poincare::NewtonOptions& opt)
    : opt_(opt) {
  n_ = probe.State().size();
  n_eff_ = n_ - probe.DefaultPinned().size();
  std::vector<std::string> names;
  for (const models::Component& c : probe.State()) names.push_back(c.name);
  for (const models::Component& c : probe.State())
    fields_.push_back({"fp_" + c.name,
                       c.unit,
                       "fixed point: " + c.doc + " (where pinned = 1: the [analysis] value, held)",
                       {}});
  fields_.push_back({"newton_iterations", "1", "Newton iterations", {}});
  fields_.push_back({"residual", "1", "max |F(s*) - s*| at the fixed point", {}});
  fields_.push_back({"jacobian",
                     "1",
                     "return-map Jacobian dF/ds at s* (row i = dF_i/ds)",
                     {n_, n_},
                     {"jac_row", "jac_col"},
                     {names, names}});
  fields_.push_back(
      {"eig_re", "1", "all eigenvalues, real part (by decreasing modulus)", {n_}, {"eig"}});
  fields_.push_back({"eig_im", "1", "all eigenvalues, imaginary part", {n_}, {"eig"}});
  fields_.push_back(
      {"eig_eff_re", "1", "effective (non-neutral) eigenvalues, real part", {n_eff_}, {"eig_eff"}});
  fields_.push_back(
      {"eig_eff_im", "1", "effective eigenvalues, imaginary part", {n_eff_}, {"eig_eff"}});
  fields_.push_back({"lambda_max", "1", "largest |effective eigenvalue|", {}});
  fields_.push_back({"stable", "1", "1 if lambda_max < 1 - stability_margin, else 0", {}});
  // Which components the search held at their [analysis] values (pin): those fp_ values are
  // the question asked, the others the answer.
  fields_.push_back({"pinned",
                     "1",
                     "1 where the fixed-point search held the component at its [analysis] value "
                     "(analysis.pin), 0 where it solved for it",
                     {n_},
                     {"state"},
                     {names}});
}

Status StabilityAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  const models::Vec u = m.NominalInput();
  const std::vector<int> pinned = Pinned(m, ctx.params.Get("pin"));
  poincare::FixedPointResult fp =
      poincare::FindFixedPoint(m, InitialState(m, ctx.params), u, pinned, opt_);
  if (!fp.status.ok()) return fp.status;  // every field NaN, never the guess (Analysis::Run)
  const FieldSpan pin_field = out["pinned"];
  for (size_t i = 0; i < n_; ++i) pin_field[i] = 0.0;
  for (int i : pinned) pin_field[size_t(i)] = 1.0;
  for (size_t i = 0; i < n_; ++i) out["fp_" + m.State()[i].name].Set(fp.s[i]);
  out["newton_iterations"].Set(fp.iterations);
  out["residual"].Set(fp.residual);
  // Newton with exact Jacobians already has dF/ds at s* (same variational map); otherwise
  // central differences (or the exact map, if Newton did not need an iteration's Jacobian).
  poincare::JacobianResult jr;
  if (fp.jacobian.size() > 0) {
    jr.status = Status::Ok();
    jr.A = fp.jacobian;
  } else {
    jr = poincare::MapJacobian(m, fp.s, u, opt_.fd_step, false, opt_.jacobian);
  }
  if (!jr.status.ok()) return jr.status;
  const FieldSpan jac = out["jacobian"];
  for (size_t i = 0; i < n_; ++i)
    for (size_t j = 0; j < n_; ++j) jac[i * n_ + j] = jr.A(i, j);
  poincare::Spectrum sp = poincare::ComputeSpectrum(jr.A, m.NeutralLeftVectors(fp.s, u));
  const FieldSpan re = out["eig_re"], im = out["eig_im"];
  for (size_t i = 0; i < n_; ++i) {
    re[i] = sp.all[i].real();
    im[i] = sp.all[i].imag();
  }
  // Fewer effective eigenvalues than n_eff_ (a deflation that removed more) stay NaN.
  const FieldSpan ere = out["eig_eff_re"], eim = out["eig_eff_im"];
  for (size_t i = 0; i < n_eff_ && i < size_t(sp.effective.size()); ++i) {
    ere[i] = sp.effective[i].real();
    eim[i] = sp.effective[i].imag();
  }
  out["lambda_max"].Set(sp.lambda_max);
  out["stable"].Set(sp.lambda_max < 1.0 - opt_.stability_margin ? 1.0 : 0.0);
  return Status::Ok();
}

AnalysisEntry StabilityAnalysis::Entry() {
  return {"stability",
          "fixed point (Newton), Jacobian, eigenvalues, lambda_max and stability per point",
          [](const models::ModelEntry& e) {
            ParamTable t = StateKeys(e);
            std::vector<std::string> words = {"default"};
            for (const models::Component& c : e.state) words.push_back(c.name);
            t.push_back(ParamSpec::Real("pin", "",
                                        "state component held at its [analysis] value while "
                                        "Newton solves for the others (one per neutral "
                                        "direction; default: the model's own, e.g. y for slip, "
                                        "none for a model without one); stored in the "
                                        "field pinned")
                            .Default(0)
                            .Choices(words));
            for (const ParamSpec& p : poincare::NewtonOptions::Table()) t.push_back(p);
            return t;
          },
          [](const ParamSet& base, const models::Model& probe, const std::string& file) {
            CheckPin(probe, base, file);
            return std::unique_ptr<Analysis>(
                new StabilityAnalysis(probe, poincare::NewtonOptions::FromParams(base)));
          }};
}

}  // namespace hopstab::analyses
