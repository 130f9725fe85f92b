#include "poincare/options.hpp"

#include <limits>

namespace hopstab::poincare {

const ParamSpecBinder<NewtonOptions>& NewtonOptions::Spec() {
  using O = NewtonOptions;
  static const ParamSpecBinder<O> s = [] {
    ParamSpecBinder<O> b;
    b.Real(&O::tol, "newton_tol", "1", "fixed-point residual tolerance").Above(0);
    b.Count(&O::max_iter, "newton_max_iter", "Newton iterations").AtLeast(1).AtMost(1000);
    b.Real(&O::fd_step, "fd_step", "1", "relative finite-difference step").Above(0).Below(1);
    b.Real(&O::max_step, "newton_max_step", "1", "largest Newton step relative to max(1, |s|)")
        .Above(0);
    b.Real(&O::stability_margin, "stability_margin", "1", "stable when lambda_max < 1 - margin")
        .AtLeast(0)
        .Below(1);
    b.Choice(&O::jacobian, "jacobian_method", {"auto", "fd"},
             "Jacobians: auto = exact (variational equations) where the model has them, else "
             "central differences; fd = always central differences")
        .unit = "1";
    return b;
  }();
  return s;
}

const ParamTable& NewtonOptions::Table() {
  static const ParamTable t = Spec().Table();
  return t;
}

NewtonOptions NewtonOptions::FromParams(const ParamSet& p) { return Spec().Make(p, ""); }

}  // namespace hopstab::poincare
