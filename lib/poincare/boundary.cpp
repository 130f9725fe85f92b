#include "poincare/boundary.hpp"

#include <cmath>
#include <limits>

namespace hopstab::poincare {

const ParamSpecBinder<BoundaryOptions>& BoundaryOptions::Spec() {
  using O = BoundaryOptions;
  static const ParamSpecBinder<O> s = [] {
    ParamSpecBinder<O> b;
    b.Real(&O::tol, "boundary_tol", "1",
           "a boundary is located to this fraction of the spacing of its two grid neighbours "
           "along the fastest axis")
        .Above(0)
        .Below(1);
    b.Count(&O::max_evals, "boundary_max_evals", "fixed-point solves per boundary at most")
        .AtLeast(1)
        .AtMost(1000);
    b.Real(&O::margin, "boundary_margin", "1",
           "a boundary needs |lambda_max - 1| above this at both neighbours (where lambda_max "
           "is 1 within the integrator's noise its sign is noise)")
        .AtLeast(0)
        .Below(1);
    return b;
  }();
  return s;
}

const ParamTable& BoundaryOptions::Table() {
  static const ParamTable t = Spec().Table();
  return t;
}

BoundaryOptions BoundaryOptions::FromParams(const ParamSet& p) { return Spec().Make(p, ""); }

bool Crosses(const BoundarySample& a, const BoundarySample& b, const BoundaryOptions& opt) {
  return a.ok && b.ok && std::isfinite(a.g) && std::isfinite(b.g) && (a.g < 0) != (b.g < 0) &&
         std::fabs(a.g) > opt.margin && std::fabs(b.g) > opt.margin;
}

BoundaryType TypeOf(std::complex<double> critical, const BoundaryOptions& opt) {
  if (std::fabs(critical.imag()) > opt.complex_tol * std::abs(critical))
    return BoundaryType::kNeimarkSacker;
  return critical.real() > 0 ? BoundaryType::kFold : BoundaryType::kPeriodDoubling;
}

Boundary LocateBoundary(double pa, const BoundarySample& a, double pb, const BoundarySample& b,
                        const std::function<BoundarySample(double)>& solve,
                        const BoundaryOptions& opt) {
  Boundary r;
  if (!Crosses(a, b, opt)) return r;
  // Bracket [x0, x1] (in either order) with g of opposite signs at its ends; w0, w1 are the
  // values regula falsi interpolates (the Illinois rule halves the one of an end kept twice
  // running, so the retained end does not stall the iteration).
  double x0 = pa, x1 = pb;
  BoundarySample s0 = a, s1 = b;
  double w0 = a.g, w1 = b.g;
  int last = -1;
  const double tol = opt.tol * std::fabs(pb - pa);
  double prev = std::numeric_limits<double>::quiet_NaN();
  bool failed = false;
  while (std::fabs(x1 - x0) > tol && r.evals < opt.max_evals) {
    const double mid = 0.5 * (x0 + x1);
    double x = x1 - w1 * (x1 - x0) / (w1 - w0);
    const double lo = std::fmin(x0, x1), hi = std::fmax(x0, x1);
    if (!(x > lo && x < hi)) x = mid;
    BoundarySample s = solve(x);
    ++r.evals;
    if (!s.ok && x != mid && r.evals < opt.max_evals) {  // try the bracket's middle instead
      x = mid;
      s = solve(x);
      ++r.evals;
    }
    if (!s.ok || !std::isfinite(s.g)) {
      failed = true;
      break;
    }
    if (s.g == 0.0) {
      x0 = x1 = x;
      s0 = s1 = s;
      break;
    }
    if ((s.g < 0) == (s1.g < 0)) {  // the crossing lies between x0 and x
      x1 = x;
      s1 = s;
      w1 = s.g;
      if (last == 1) w0 *= 0.5;
      last = 1;
    } else {
      x0 = x;
      s0 = s;
      w0 = s.g;
      if (last == 0) w1 *= 0.5;
      last = 0;
    }
    // Regula falsi narrows the bracket from one side, so its width can stay large while the
    // iterates converge: successive iterates closer than tol also end the search.
    if (std::fabs(x - prev) <= tol) break;
    prev = x;
  }
  // The crossing: the linear zero of lambda_max - 1 on the final bracket (within it).
  r.value = s1.g == s0.g ? 0.5 * (x0 + x1) : x1 - s1.g * (x1 - x0) / (s1.g - s0.g);
  r.offset = (r.value - pa) / (pb - pa);
  const BoundarySample& near = std::fabs(s0.g) < std::fabs(s1.g) ? s0 : s1;
  r.critical = near.critical;
  r.type =
      failed || std::fabs(near.g) > opt.jump_tol ? BoundaryType::kJump : TypeOf(near.critical, opt);
  return r;
}

}  // namespace hopstab::poincare
