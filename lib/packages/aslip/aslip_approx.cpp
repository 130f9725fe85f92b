#include "packages/aslip/aslip_approx.hpp"

#include <cmath>

namespace hopstab::models::aslip_approx {
namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

LegSegment LegSegment::From(double l, double ld, double r0, double v, double w) {
  LegSegment s;
  s.r0 = r0;
  s.v = v;
  s.w = w;
  s.A = l - r0;
  s.B = (ld - v) / w;
  return s;
}

double LegSegment::L(double tau) const {
  return r0 + v * tau + A * std::cos(w * tau) + B * std::sin(w * tau);
}
double LegSegment::Ld(double tau) const {
  return v + w * (B * std::cos(w * tau) - A * std::sin(w * tau));
}
double LegSegment::Ldd(double tau) const {
  return -w * w * (A * std::cos(w * tau) + B * std::sin(w * tau));
}

double LegSegment::FirstLdZero(bool rising) const {
  // l' = v + w a cos(w tau + phi), a cos(phi) = B, a sin(phi) = A.
  const double a = std::hypot(A, B);
  if (a <= 0.0) return -1.0;
  const double c = -v / (w * a);
  if (c <= -1.0 || c >= 1.0) return -1.0;
  const double phi = std::atan2(A, B);
  // Rising zero: l'' > 0 there, i.e. sin(w tau + phi) < 0: w tau + phi = -acos(c) + 2 pi n.
  // Falling zero: w tau + phi = +acos(c) + 2 pi n.
  const double base = (rising ? -std::acos(c) : std::acos(c)) - phi;
  double n = std::ceil(-base / (2.0 * kPi));
  double tau = (base + 2.0 * kPi * n) / w;
  if (tau <= 0.0) tau += 2.0 * kPi / w;
  return tau;
}

AngleSegment::AngleSegment(const LegSegment& leg, double u0, double ud0, double rb, double g,
                           bool first_order)
    : first_order_(first_order) {
  const double lambda2 = g / rb;
  lambda_ = std::sqrt(lambda2);
  c_plus_ = u0 + ud0 / lambda_;
  c_minus_ = u0 - ud0 / lambda_;
  const double w = leg.w;
  const double delta = w * w + lambda2;
  const std::complex<double> wc(leg.A, -leg.B);  // w(tau) = Re[wc e^{i w tau}]
  sp_ = {lambda_, w};
  sm_ = {-lambda_, w};
  const std::complex<double> f_common = -(delta / (2.0 * rb)) * wc;
  kp_ = f_common * c_plus_ / (sp_ * sp_ - lambda2);
  km_ = f_common * c_minus_ / (sm_ * sm_ - lambda2);
  // u1(0) = u1'(0) = 0.
  d_ = -(kp_ + km_).real();
  e_ = -(kp_ * sp_ + km_ * sm_).real() / lambda_;
}

void AngleSegment::Eval(double tau, double& u, double& ud) const {
  const double ep = std::exp(lambda_ * tau);
  const double em = 1.0 / ep;
  u = 0.5 * (c_plus_ * ep + c_minus_ * em);
  ud = 0.5 * lambda_ * (c_plus_ * ep - c_minus_ * em);
  if (!first_order_) return;
  const double wt = sp_.imag() * tau;
  const std::complex<double> z(std::cos(wt), std::sin(wt));
  const double ch = 0.5 * (ep + em), sh = 0.5 * (ep - em);
  u += ((kp_ * ep + km_ * em) * z).real() + d_ * ch + e_ * sh;
  ud += ((kp_ * sp_ * ep + km_ * sm_ * em) * z).real() + lambda_ * (d_ * sh + e_ * ch);
}

}  // namespace hopstab::models::aslip_approx
