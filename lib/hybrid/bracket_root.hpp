// The root of f inside a bracket [a, b] whose ends have f of opposite signs: TOMS 748
// (Alefeld, Potra & Shi 1995; Boost.Math's toms748_solve) until the bracket is narrower than
// `tol` or `max_iter` evaluations are spent. The final bracket is returned, and each caller
// takes the point it needs: the engine's guard search the end on the crossed side (so the
// guard is not armed again after the reset), a model's take-off or touch-down time the
// midpoint.
#pragma once

#include <boost/math/tools/toms748_solve.hpp>
#include <cmath>
#include <cstdint>
#include <utility>

namespace hopstab::hybrid {

template <class F>
std::pair<double, double> BracketRoot(F&& f, double a, double b, double fa, double fb, double tol,
                                      int max_iter) {
  std::uintmax_t iters = static_cast<std::uintmax_t>(max_iter);
  auto narrow = [tol](double x, double y) { return std::fabs(y - x) <= tol; };
  return boost::math::tools::toms748_solve(f, a, b, fa, fb, narrow, iters);
}

}  // namespace hopstab::hybrid
