#include "poincare/options.hpp"

#include <limits>

namespace hopstab::poincare {

const ParamTable& NewtonOptions::Table() {
  static const NewtonOptions d;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  static const ParamTable t = {
      {"newton_tol", "1", d.tol, 0, kInf, false, false, "fixed-point residual tolerance"},
      {"newton_max_iter",
       "1",
       double(d.max_iter),
       1,
       1000,
       true,
       true,
       "Newton iterations",
       {},
       true},
      {"fd_step", "1", d.fd_step, 0, 1, false, false, "relative finite-difference step"},
      {"newton_max_step", "1", d.max_step, 0, kInf, false, false,
       "largest Newton step relative to max(1, |s|)"},
      {"stability_margin", "1", d.stability_margin, 0, 1, true, false,
       "stable when lambda_max < 1 - margin"},
      ParamSpec::Real("jacobian_method", "1",
                      "Jacobians: auto = exact (variational equations) where the model has "
                      "them, else central differences; fd = always central differences")
          .Default(double(int(d.jacobian)))
          .Choices({"auto", "fd"}),
  };
  return t;
}

NewtonOptions NewtonOptions::FromParams(const ParamSet& p) {
  NewtonOptions o;
  o.tol = p.Get("newton_tol");
  o.max_iter = int(p.Get("newton_max_iter"));
  o.fd_step = p.Get("fd_step");
  o.max_step = p.Get("newton_max_step");
  o.stability_margin = p.Get("stability_margin");
  o.jacobian = JacobianMethod(int(p.Get("jacobian_method")));
  return o;
}

}  // namespace hopstab::poincare
