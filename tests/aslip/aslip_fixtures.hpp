// Shared fixtures of the active-SLIP tests: Table I parameters at gamma = 20 and short ways to
// write an apex state and an input.
#pragma once

#include "packages/aslip/aslip.hpp"

namespace hopstab::models::aslip_test {

constexpr double kPi = 3.14159265358979323846;

// Table I (M = 80 kg, l0 = 1 m), gamma = k l0 / (M g) = 20, theta_td = 103 deg.
inline AslipParams Table1() {
  AslipParams p;
  p.mass = 80;
  p.l0 = 1;
  p.g = 9.81;
  p.k = 20 * p.mass * p.g / p.l0;
  p.theta_td = 103 * kPi / 180;
  return p;
}
inline Vec Apex(double y, double xd) {
  Vec s(2);
  s << y, xd;
  return s;
}
// (theta_td in degrees, l_c1 [m], l_c2 [m]).
inline Vec In(double th_deg, double c1, double c2) {
  Vec u(3);
  u << th_deg * kPi / 180, c1, c2;
  return u;
}

}  // namespace hopstab::models::aslip_test
