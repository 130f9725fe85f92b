// Closed forms of the active-SLIP stance phase (Piovan & Byl, sec. III-A, eqs. (5)-(10)).
//
// With the partial feedback linearisation l_nl of eq. (4) the leg length obeys
//   l'' = -w^2 (l - l0 - l_c(t)),   w = sqrt(k / M),
// with l_c(t) = c0 + v tau piecewise linear in time (tau = time since the segment start).
// One segment is then solved exactly by
//   l(tau) = R(tau) + A cos(w tau) + B sin(w tau),   R(tau) = r0 + v tau,   r0 = l0 + c0,
//   A = l(0) - r0,   B = (l'(0) - v) / w.
// This is eq. (5) (v = v_c, transition) and eq. (6) (v = 0, settled) written with (A, B)
// instead of the paper's (a, beta): a = hypot(A, B), beta = atan2(-B, A). The paper's
// a = (l - r)/cos(beta) is 0/0 at touch-down (l = l0, c0 = 0 so A = 0, beta = +-pi/2); the
// (A, B) form has no such singularity.
//
// Leg angle: alpha = theta - pi/2, small-angle form of eq. (2) -> eq. (7); alpha = u / l turns
// it into u'' = q(t) u with q = (l'' + g) / l (eq. (8), exact given sin(alpha) ~ alpha).
// With w(tau) = A cos + B sin and R frozen at a representative value Rb over the segment,
//   q = (g - w^2 w(tau)) / (Rb + w(tau)) ~ lambda^2 - eps delta cos(w tau + beta),
//   lambda^2 = g / Rb,  eps = a / Rb,  delta = w^2 + g / Rb       (the Mathieu form (9)),
// which is the paper's settled-segment expansion with r = l0 + l_c (the extracted text's
// "r = l(t_c) + l_c" and "z = l(t_c)/(l0 + l_c)" are garbled: eps = a / r follows from
// dividing l = r + a cos(.) by r). For the constant-velocity transition the paper writes
// eq. (10) in psi = w t + beta with xi = v_c / (c1 w - beta v_c) and freezes the xi psi
// term at psi = pi/2 (giving its 2/(2 + pi xi) factors): that is R frozen at the touch-down
// value. We freeze R at the middle of the segment instead (Rb = r0 + v T / 2, T the expected
// segment length), which makes the transition form reduce to the settled one as v -> 0
// (tested) and is a little more accurate. Then u = u0 + eps u1 with
//   u0'' - lambda^2 u0 = 0,   u1'' - lambda^2 u1 = -delta u0 cos(w tau + beta),
// u0 carrying the initial conditions and u1(0) = u1'(0) = 0; u1 is solved in closed form
// with complex exponentials (forcing e^{(+-lambda + i w) tau}, never resonant since w > 0).
// (u, u') is continuous across segment boundaries (u = l alpha, u' = l' alpha + l alpha').
//
// The first-order truncation is the approximation's error, not the small angle (issue 14:
// scripts/aslip_truncation_check.py, median PE_xdot 14.8 % first order vs 0.17 % for eq. (8)
// solved as it stands, gamma = 20). So there is a second angle solution, `linear`: eq. (8)
// u'' = q(tau) u with q = (l'' + g) / l on the segment's own leg solution (no frozen R, no
// expansion), integrated by classical RK4 on a uniform mesh of the segment and evaluated in
// between by cubic Hermite interpolation (u' is the slope of u, q u the slope of u'). The
// leg's cos / sin at the mesh's half steps come from one rotation recurrence, so a segment
// costs a few hundred flops and no transcendental per step.
#pragma once

#include <array>
#include <complex>

namespace hopstab::models::aslip_approx {

// One segment of the leg-length solution: l(tau) = r0 + v tau + A cos(w tau) + B sin(w tau).
struct LegSegment {
  double r0 = 0.0;  // l0 + l_c at the segment start (+ any frozen offset) [m]
  double v = 0.0;   // actuator speed over the segment [m/s]
  double A = 0.0;   // [m]
  double B = 0.0;   // [m]
  double w = 0.0;   // sqrt(k/M) [rad/s]

  // Segment starting from leg length l, rate ld, with actuator offset r0 and speed v.
  static LegSegment From(double l, double ld, double r0, double v, double w);
  double L(double tau) const;    // leg length [m]
  double Ld(double tau) const;   // leg-length rate [m/s]
  double Ldd(double tau) const;  // leg-length acceleration [m/s^2]
  // First tau > 0 at which l' crosses zero upward (rising = true, the bottom of the stance)
  // or downward (rising = false, the top); a negative value when l' never vanishes.
  double FirstLdZero(bool rising) const;
};

// How u = l alpha is solved over a segment.
enum class AngleOrder {
  kZeroth,      // u0 alone (for tests)
  kFirstOrder,  // u0 + eps u1, the paper's expansion (eqs. (9)-(10))
  kLinear,      // eq. (8) integrated as it stands on the exact leg solution
};

// Approximate u = l alpha over one segment.
class AngleSegment {
 public:
  static constexpr int kMaxSteps = 256;
  // u0, ud0: u and u' at tau = 0; rb: the frozen R; g: gravity; includes the eps u1 term
  // when first_order is true (false gives the zeroth order u0 alone, for tests).
  AngleSegment(const LegSegment& leg, double u0, double ud0, double rb, double g,
               bool first_order = true);
  // Any order; kLinear meshes [0, tau_end] with `steps` (1 ... kMaxSteps) RK4 steps (rb is
  // then unused). Eval is meant for 0 <= tau <= tau_end.
  AngleSegment(const LegSegment& leg, double u0, double ud0, double rb, double g, AngleOrder order,
               double tau_end, int steps);
  // u(tau) and u'(tau).
  void Eval(double tau, double& u, double& ud) const;

 private:
  void InitExpansion(const LegSegment& leg, double u0, double ud0, double rb, double g);
  void InitLinear(const LegSegment& leg, double u0, double ud0, double g, double tau_end,
                  int steps);
  AngleOrder order_ = AngleOrder::kFirstOrder;
  // kLinear: the mesh (step h_, n_ steps) and u, u', q at its nodes.
  double h_ = 0.0;
  int n_ = 0;
  // Left uninitialised: only the first n_ + 1 are written and read, and zeroing 6 kB per
  // segment cost the (default) first-order map about 8 %.
  std::array<double, kMaxSteps + 1> nu_, nud_, nq_;

  double lambda_ = 0.0;
  double c_plus_ = 0.0, c_minus_ = 0.0;  // u0 = (c+ e^{l tau} + c- e^{-l tau}) / 2
  std::complex<double> kp_, km_;         // particular-solution coefficients
  std::complex<double> sp_, sm_;         // exponents +-lambda + i w
  double d_ = 0.0, e_ = 0.0;             // homogeneous correction of u1 (cosh, sinh)
};

}  // namespace hopstab::models::aslip_approx
