// Forward-mode automatic differentiation with K directions: a value and its K partial
// derivatives. Used for flow Jacobians of models whose right-hand side is written once as a
// template (e.g. the TSLIP's eq. 2 forces), so the Jacobian cannot drift from the flow.
// Each operation's value part is the same double arithmetic as the plain expression.
#pragma once

#include <array>
#include <cmath>

namespace hopstab::hybrid {

template <int K>
struct Dual {
  double v = 0.0;
  std::array<double, K> d{};

  Dual() = default;
  Dual(double value) : v(value) {}  // NOLINT: constants mix freely with duals
  // The independent variable number i (derivative 1 in direction i).
  static Dual Var(double value, int i) {
    Dual x(value);
    x.d[i] = 1.0;
    return x;
  }
};

template <int K>
Dual<K> operator+(const Dual<K>& a, const Dual<K>& b) {
  Dual<K> r(a.v + b.v);
  for (int i = 0; i < K; ++i) r.d[i] = a.d[i] + b.d[i];
  return r;
}
template <int K>
Dual<K> operator-(const Dual<K>& a, const Dual<K>& b) {
  Dual<K> r(a.v - b.v);
  for (int i = 0; i < K; ++i) r.d[i] = a.d[i] - b.d[i];
  return r;
}
template <int K>
Dual<K> operator*(const Dual<K>& a, const Dual<K>& b) {
  Dual<K> r(a.v * b.v);
  for (int i = 0; i < K; ++i) r.d[i] = a.d[i] * b.v + a.v * b.d[i];
  return r;
}
template <int K>
Dual<K> operator/(const Dual<K>& a, const Dual<K>& b) {
  Dual<K> r(a.v / b.v);
  const double inv = 1.0 / b.v;
  for (int i = 0; i < K; ++i) r.d[i] = (a.d[i] - r.v * b.d[i]) * inv;
  return r;
}
// Mixed with plain doubles (no derivative part).
template <int K>
Dual<K> operator+(const Dual<K>& a, double b) {
  return a + Dual<K>(b);
}
template <int K>
Dual<K> operator+(double a, const Dual<K>& b) {
  return Dual<K>(a) + b;
}
template <int K>
Dual<K> operator-(const Dual<K>& a, double b) {
  return a - Dual<K>(b);
}
template <int K>
Dual<K> operator-(double a, const Dual<K>& b) {
  return Dual<K>(a) - b;
}
template <int K>
Dual<K> operator*(const Dual<K>& a, double b) {
  Dual<K> r(a.v * b);
  for (int i = 0; i < K; ++i) r.d[i] = a.d[i] * b;
  return r;
}
template <int K>
Dual<K> operator*(double a, const Dual<K>& b) {
  Dual<K> r(a * b.v);
  for (int i = 0; i < K; ++i) r.d[i] = a * b.d[i];
  return r;
}
template <int K>
Dual<K> operator/(const Dual<K>& a, double b) {
  Dual<K> r(a.v / b);
  for (int i = 0; i < K; ++i) r.d[i] = a.d[i] / b;
  return r;
}
template <int K>
Dual<K> operator/(double a, const Dual<K>& b) {
  return Dual<K>(a) / b;
}

template <int K>
Dual<K> sqrt(const Dual<K>& a) {
  Dual<K> r(std::sqrt(a.v));
  const double h = 0.5 / r.v;
  for (int i = 0; i < K; ++i) r.d[i] = a.d[i] * h;
  return r;
}
template <int K>
Dual<K> sin(const Dual<K>& a) {
  Dual<K> r(std::sin(a.v));
  const double c = std::cos(a.v);
  for (int i = 0; i < K; ++i) r.d[i] = a.d[i] * c;
  return r;
}
template <int K>
Dual<K> cos(const Dual<K>& a) {
  Dual<K> r(std::cos(a.v));
  const double s = -std::sin(a.v);
  for (int i = 0; i < K; ++i) r.d[i] = a.d[i] * s;
  return r;
}

}  // namespace hopstab::hybrid
