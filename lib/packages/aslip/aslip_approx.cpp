#include "packages/aslip/aslip_approx.hpp"

#include <algorithm>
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
    : order_(first_order ? AngleOrder::kFirstOrder : AngleOrder::kZeroth) {
  InitExpansion(leg, u0, ud0, rb, g);
}

AngleSegment::AngleSegment(const LegSegment& leg, double u0, double ud0, double rb, double g,
                           AngleOrder order, double tau_end, int steps)
    : order_(order) {
  if (order == AngleOrder::kLinear)
    InitLinear(leg, u0, ud0, g, tau_end, steps);
  else
    InitExpansion(leg, u0, ud0, rb, g);
}

void AngleSegment::InitLinear(const LegSegment& leg, double u0, double ud0, double g,
                              double tau_end, int steps) {
  n_ = std::clamp(steps, 1, kMaxSteps);
  h_ = (tau_end > 0.0 ? tau_end : 0.0) / n_;
  // cos / sin of w tau at the half steps tau = j h / 2 by rotation (re-anchored every 32
  // half steps so that rounding does not build up over long meshes).
  const double half = 0.5 * h_ * leg.w;
  const double cr = std::cos(half), sr = std::sin(half);
  double c = 1.0, sn = 0.0;
  auto q_at = [&](int j) {  // q at tau = j h / 2, advancing (c, sn) to the next half step
    const double l = leg.r0 + leg.v * (0.5 * h_ * j) + leg.A * c + leg.B * sn;
    const double ldd = -leg.w * leg.w * (leg.A * c + leg.B * sn);
    const double nc = c * cr - sn * sr, ns = sn * cr + c * sr;
    if ((j + 1) % 32 == 0) {
      c = std::cos(half * (j + 1));
      sn = std::sin(half * (j + 1));
    } else {
      c = nc;
      sn = ns;
    }
    return (ldd + g) / l;
  };
  double u = u0, ud = ud0;
  double q0 = q_at(0);
  nu_[0] = u;
  nud_[0] = ud;
  nq_[0] = q0;
  for (int k = 0; k < n_; ++k) {
    const double qm = q_at(2 * k + 1), q1 = q_at(2 * k + 2);
    // y = (u, u'), y' = (u', q u).
    const double k1u = ud, k1v = q0 * u;
    const double k2u = ud + 0.5 * h_ * k1v, k2v = qm * (u + 0.5 * h_ * k1u);
    const double k3u = ud + 0.5 * h_ * k2v, k3v = qm * (u + 0.5 * h_ * k2u);
    const double k4u = ud + h_ * k3v, k4v = q1 * (u + h_ * k3u);
    u += h_ / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
    ud += h_ / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    q0 = q1;
    nu_[k + 1] = u;
    nud_[k + 1] = ud;
    nq_[k + 1] = q1;
  }
}

void AngleSegment::InitExpansion(const LegSegment& leg, double u0, double ud0, double rb,
                                 double g) {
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
  if (order_ == AngleOrder::kLinear) {
    if (!(h_ > 0.0)) {
      u = nu_[0];
      ud = nud_[0];
      return;
    }
    // Cubic Hermite on the node interval holding tau (the last one beyond the mesh).
    const int k = std::clamp(int(tau / h_), 0, n_ - 1);
    const double s = tau / h_ - k, s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
                 h11 = s3 - s2;
    u = h00 * nu_[k] + h_ * h10 * nud_[k] + h01 * nu_[k + 1] + h_ * h11 * nud_[k + 1];
    ud = h00 * nud_[k] + h_ * h10 * nq_[k] * nu_[k] + h01 * nud_[k + 1] +
         h_ * h11 * nq_[k + 1] * nu_[k + 1];
    return;
  }
  const double ep = std::exp(lambda_ * tau);
  const double em = 1.0 / ep;
  u = 0.5 * (c_plus_ * ep + c_minus_ * em);
  ud = 0.5 * lambda_ * (c_plus_ * ep - c_minus_ * em);
  if (order_ == AngleOrder::kZeroth) return;
  const double wt = sp_.imag() * tau;
  const std::complex<double> z(std::cos(wt), std::sin(wt));
  const double ch = 0.5 * (ep + em), sh = 0.5 * (ep - em);
  u += ((kp_ * ep + km_ * em) * z).real() + d_ * ch + e_ * sh;
  ud += ((kp_ * sp_ * ep + km_ * sm_ * em) * z).real() + lambda_ * (d_ * sh + e_ * ch);
}

}  // namespace hopstab::models::aslip_approx
