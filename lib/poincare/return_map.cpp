#include "poincare/return_map.hpp"

#include <algorithm>
#include <cmath>

namespace hopstab::poincare {

JacobianResult MapJacobian(const models::Model& m, const Vec& s, const Vec& u, double fd_step,
                           bool with_input, JacobianMethod method) {
  if (!UsesExactJacobian(m, method)) return MapJacobianFd(m, s, u, fd_step, with_input);
  JacobianResult r;
  const models::MapResult mr = m.MapWithJacobian(s, u, &r.A, with_input ? &r.B : nullptr);
  r.status = mr.status;
  r.exact = true;
  return r;
}

JacobianResult MapJacobianFd(const models::Model& m, const Vec& s, const Vec& u, double fd_step,
                             bool with_input) {
  JacobianResult r;
  const int n = int(s.size());
  const int nu = int(u.size());
  r.A.resize(n, n);
  if (with_input) r.B.resize(n, nu);
  auto column = [&](Vec s1, Vec u1, Vec s2, Vec u2, double two_h, auto col) -> bool {
    models::MapResult p = m.Map(s1, u1);
    if (!p.status.ok()) {
      r.status = p.status;
      return false;
    }
    models::MapResult q = m.Map(s2, u2);
    if (!q.status.ok()) {
      r.status = q.status;
      return false;
    }
    col = (p.next - q.next) / two_h;
    return true;
  };
  for (int i = 0; i < n; ++i) {
    const double h = fd_step * std::max(1.0, std::fabs(s[i]));
    Vec sp = s, sm = s;
    sp[i] += h;
    sm[i] -= h;
    if (!column(sp, u, sm, u, 2 * h, r.A.col(i))) return r;
  }
  if (with_input) {
    for (int j = 0; j < nu; ++j) {
      const double h = fd_step * std::max(1.0, std::fabs(u[j]));
      Vec up = u, um = u;
      up[j] += h;
      um[j] -= h;
      if (!column(s, up, s, um, 2 * h, r.B.col(j))) return r;
    }
  }
  r.status = Status::Ok();
  return r;
}

}  // namespace hopstab::poincare
