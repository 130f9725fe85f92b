#include "poincare/eigen.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>

namespace hopstab::poincare {
namespace {
CVec SortedEigenvalues(const Mat& M) {
  if (M.rows() == 0) return CVec(0);
  Eigen::EigenSolver<Mat> es(M, false);
  CVec ev = es.eigenvalues();
  std::vector<std::complex<double>> v(ev.data(), ev.data() + ev.size());
  // Decreasing modulus; ties broken by real then imaginary part so the order is deterministic.
  std::sort(v.begin(), v.end(), [](auto a, auto b) {
    if (std::abs(a) != std::abs(b)) return std::abs(a) > std::abs(b);
    if (a.real() != b.real()) return a.real() > b.real();
    return a.imag() > b.imag();
  });
  CVec out(ev.size());
  for (int i = 0; i < out.size(); ++i) out[i] = v[i];
  return out;
}
}  // namespace

Spectrum ComputeSpectrum(const Mat& J, const std::vector<Vec>& neutral) {
  Spectrum sp;
  sp.all = SortedEigenvalues(J);
  const int n = int(J.rows());
  const int k = int(neutral.size());
  if (k == 0) {
    sp.effective = sp.all;
  } else {
    // Orthonormal basis of the common kernel of the w's: the last n-k columns of the full Q of
    // a QR of W = [w_1 ... w_k].
    Mat W(n, k);
    for (int i = 0; i < k; ++i) W.col(i) = neutral[i];
    Eigen::HouseholderQR<Mat> qr(W);
    Mat Q = qr.householderQ() * Mat::Identity(n, n);
    Mat Qk = Q.rightCols(n - k);
    sp.effective = SortedEigenvalues(Qk.transpose() * J * Qk);
  }
  sp.lambda_max = sp.effective.size() ? std::abs(sp.effective[0]) : 0.0;
  return sp;
}

}  // namespace hopstab::poincare
