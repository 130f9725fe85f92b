#include "analyses/stability_analysis.hpp"

#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"

namespace hopstab::analyses {

StabilityAnalysis::StabilityAnalysis(const models::Model& probe,
                                     const poincare::NewtonOptions& opt)
    : opt_(opt) {
  n_ = probe.State().size();
  n_eff_ = n_ - probe.DefaultPinned().size();
  std::vector<std::string> names;
  for (const models::Component& c : probe.State()) names.push_back(c.name);
  for (const models::Component& c : probe.State())
    fields_.push_back({"fp_" + c.name, c.unit, "fixed point: " + c.doc, {}});
  fields_.push_back({"newton_iterations", "1", "Newton iterations", {}});
  fields_.push_back({"residual", "1", "max |F(s*) - s*| at the fixed point", {}});
  fields_.push_back({"jacobian", "1", "return-map Jacobian dF/ds at s* (row i = dF_i/ds)",
                     {n_, n_}, {"jac_row", "jac_col"}, {names, names}});
  fields_.push_back({"eig_re", "1", "all eigenvalues, real part (by decreasing modulus)", {n_},
                     {"eig"}});
  fields_.push_back({"eig_im", "1", "all eigenvalues, imaginary part", {n_}, {"eig"}});
  fields_.push_back({"eig_eff_re", "1", "effective (non-neutral) eigenvalues, real part",
                     {n_eff_}, {"eig_eff"}});
  fields_.push_back({"eig_eff_im", "1", "effective eigenvalues, imaginary part", {n_eff_},
                     {"eig_eff"}});
  fields_.push_back({"lambda_max", "1", "largest |effective eigenvalue|", {}});
  fields_.push_back({"stable", "1", "1 if lambda_max < 1 - stability_margin, else 0", {}});
}

Status StabilityAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  const models::Vec u = m.NominalInput();
  poincare::FixedPointResult fp =
      poincare::FindFixedPoint(m, InitialState(m, ctx.params), u, m.DefaultPinned(), opt_);
  if (!fp.status.ok()) return fp.status;  // every field NaN, never the guess (Analysis::Run)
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
            for (const ParamSpec& p : poincare::NewtonOptions::Table()) t.push_back(p);
            return t;
          },
          [](const ParamSet& base, const models::Model& probe, const std::string&) {
            return std::unique_ptr<Analysis>(
                new StabilityAnalysis(probe, poincare::NewtonOptions::FromParams(base)));
          }};
}

}  // namespace hopstab::analyses
