#include "analyses/stability_analysis.hpp"

#include "poincare/eigen.hpp"
#include "poincare/fixed_point.hpp"

namespace hopstab::analyses {

StabilityAnalysis::StabilityAnalysis(const models::Model& probe,
                                     const poincare::NewtonOptions& opt)
    : opt_(opt) {
  n_ = probe.State().size();
  const models::Vec s0 = models::Vec::Zero(n_);
  n_eff_ = n_ - probe.DefaultPinned().size();
  for (const models::Component& c : probe.State())
    fields_.push_back({"fp_" + c.name, c.unit, "fixed point: " + c.doc, {}});
  fields_.push_back({"newton_iterations", "1", "Newton iterations", {}});
  fields_.push_back({"residual", "1", "max |F(s*) - s*| at the fixed point", {}});
  fields_.push_back({"jacobian", "1", "return-map Jacobian dF/ds at s* (row-major)", {n_, n_}});
  fields_.push_back({"eig_re", "1", "all eigenvalues, real part (by decreasing modulus)", {n_}});
  fields_.push_back({"eig_im", "1", "all eigenvalues, imaginary part", {n_}});
  fields_.push_back({"eig_eff_re", "1", "effective (non-neutral) eigenvalues, real part", {n_eff_}});
  fields_.push_back({"eig_eff_im", "1", "effective eigenvalues, imaginary part", {n_eff_}});
  fields_.push_back({"lambda_max", "1", "largest |effective eigenvalue|", {}});
  fields_.push_back({"stable", "1", "1 if lambda_max < 1 - stability_margin, else 0", {}});
}

Status StabilityAnalysis::Run(const PointContext& ctx, double* out) const {
  const models::Model& m = ctx.model;
  const models::Vec u = m.NominalInput();
  poincare::FixedPointResult fp =
      poincare::FindFixedPoint(m, InitialState(m, ctx.params), u, m.DefaultPinned(), opt_);
  double* o = out;
  for (size_t i = 0; i < n_; ++i) *o++ = fp.s[i];
  *o++ = fp.iterations;
  *o++ = fp.residual;
  if (!fp.status.ok()) return fp.status;
  poincare::JacobianResult jr = poincare::MapJacobian(m, fp.s, u, opt_.fd_step);
  if (!jr.status.ok()) return jr.status;
  for (size_t i = 0; i < n_; ++i)
    for (size_t j = 0; j < n_; ++j) *o++ = jr.A(i, j);
  poincare::Spectrum sp = poincare::ComputeSpectrum(jr.A, m.NeutralLeftVectors(fp.s, u));
  for (size_t i = 0; i < n_; ++i) *o++ = sp.all[i].real();
  for (size_t i = 0; i < n_; ++i) *o++ = sp.all[i].imag();
  for (size_t i = 0; i < n_eff_; ++i) *o++ = i < size_t(sp.effective.size()) ? sp.effective[i].real() : 0.0;
  for (size_t i = 0; i < n_eff_; ++i) *o++ = i < size_t(sp.effective.size()) ? sp.effective[i].imag() : 0.0;
  *o++ = sp.lambda_max;
  *o++ = sp.lambda_max < 1.0 - opt_.stability_margin ? 1.0 : 0.0;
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
