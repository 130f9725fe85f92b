#include "poincare/fixed_point.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace hopstab::poincare {

FixedPointResult FindFixedPoint(const models::Model& m, const Vec& s0, const Vec& u,
                                const std::vector<int>& pinned, const NewtonOptions& opt) {
  FixedPointResult r;
  r.s = s0;
  const int n = int(s0.size());
  std::vector<int> free;
  for (int i = 0; i < n; ++i)
    if (std::find(pinned.begin(), pinned.end(), i) == pinned.end()) free.push_back(i);
  const int nf = int(free.size());

  const bool exact = UsesExactJacobian(m, opt.jacobian);
  // With exact Jacobians every evaluation also gives dF/ds there (into *jac).
  auto residual = [&](const Vec& s, Vec* res, Vec* full, Mat* jac = nullptr) -> Status {
    models::MapResult mr = jac ? m.MapWithJacobian(s, u, jac, nullptr) : m.Map(s, u);
    if (!mr.status.ok()) return mr.status;
    Vec d = mr.next - s;
    if (full) *full = d;
    res->resize(nf);
    for (int k = 0; k < nf; ++k) (*res)[k] = d[free[k]];
    return Status::Ok();
  };

  Vec f, full;
  Mat jac;
  Mat* jac_out = exact ? &jac : nullptr;
  Status st = residual(r.s, &f, &full, jac_out);
  if (!st.ok()) {
    r.status = st;
    return r;
  }
  for (r.iterations = 0; r.iterations <= opt.max_iter; ++r.iterations) {
    r.residual = full.cwiseAbs().maxCoeff();
    if (f.size() == 0 || f.cwiseAbs().maxCoeff() <= opt.tol) {
      r.status = Status::Ok();
      r.status.iterations = r.iterations;
      r.status.residual = r.residual;
      if (exact) r.jacobian = jac;
      return r;
    }
    if (r.iterations == opt.max_iter) break;
    // Jacobian of the residual on the free components by forward differences from the
    // residual we already have: Newton needs only an approximate Jacobian (its O(h) error
    // slows convergence by a factor ~h per step), and this halves the maps per iteration.
    // The Jacobian reported for stability is central (return_map.hpp).
    Mat Jf(nf, nf);
    if (exact) {
      // d(F_i(s) - s_i)/ds_j on the free components.
      for (int a = 0; a < nf; ++a)
        for (int c = 0; c < nf; ++c) Jf(a, c) = jac(free[a], free[c]) - (a == c ? 1.0 : 0.0);
    }
    for (int c = 0; c < nf && !exact; ++c) {
      const int i = free[c];
      double h = opt.fd_step * std::max(1.0, std::fabs(r.s[i]));
      Vec sp = r.s, fp;
      sp[i] += h;
      Status a = residual(sp, &fp, nullptr);
      if (!a.ok()) {  // the forward side fails (e.g. a boundary of the domain): go backwards
        sp[i] = r.s[i] - h;
        h = -h;
        a = residual(sp, &fp, nullptr);
      }
      if (!a.ok()) {
        r.status = a;
        return r;
      }
      Jf.col(c) = (fp - f) / h;
    }
    Eigen::FullPivLU<Mat> lu(Jf);
    if (!lu.isInvertible()) {
      r.status = Status::Fail(Outcome::kSingular, "singular Newton Jacobian");
      return r;
    }
    Vec step = -lu.solve(f);
    // Backtracking: halve the step until the residual decreases (or the map succeeds).
    const double scale = opt.max_step * std::max(1.0, r.s.cwiseAbs().maxCoeff());
    const double norm = step.cwiseAbs().maxCoeff();
    if (norm > scale) step *= scale / norm;
    double alpha = 1.0;
    bool accepted = false;
    for (int ls = 0; ls < 12 && !accepted; ++ls, alpha *= 0.5) {
      Vec trial = r.s;
      for (int k = 0; k < nf; ++k) trial[free[k]] += alpha * step[k];
      Vec ft, fullt;
      Mat jact;
      if (!residual(trial, &ft, &fullt, exact ? &jact : nullptr).ok()) continue;
      if (ft.cwiseAbs().maxCoeff() < f.cwiseAbs().maxCoeff() || ls == 11) {
        r.s = trial;
        f = ft;
        full = fullt;
        if (exact) jac = jact;
        accepted = true;
      }
    }
    if (!accepted) {
      r.status = Status::Fail(Outcome::kNoConvergence, "Newton line search failed");
      return r;
    }
  }
  r.status = Status::Fail(Outcome::kNoConvergence, "Newton did not converge");
  r.status.iterations = r.iterations;
  r.status.residual = r.residual;
  return r;
}

}  // namespace hopstab::poincare
