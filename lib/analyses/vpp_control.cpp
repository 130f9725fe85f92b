#include "analyses/vpp_control.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <complex>
#include <limits>

#include "analyses/field_writer.hpp"
#include "common/errors.hpp"
#include "control/vpp_entries.hpp"

namespace hopstab::analyses {
namespace {
// Eigenvalues sorted by decreasing modulus (ties by real, then imaginary part).
std::vector<std::complex<double>> Eig(const control::Mat& M) {
  Eigen::EigenSolver<control::Mat> es(M, false);
  std::vector<std::complex<double>> v(es.eigenvalues().data(),
                                      es.eigenvalues().data() + es.eigenvalues().size());
  std::sort(v.begin(), v.end(), [](auto a, auto b) {
    if (std::abs(a) != std::abs(b)) return std::abs(a) > std::abs(b);
    if (a.real() != b.real()) return a.real() > b.real();
    return a.imag() > b.imag();
  });
  return v;
}
}  // namespace

VppControlAnalysis::VppControlAnalysis(const control::VppDesign& d, double y_design)
    : d_(d), y_design_(y_design) {
  auto eig = [this](const std::string& n, const std::string& doc) {
    fields_.push_back({n + "_re", "1", doc + ", real parts by decreasing modulus", {3}, {"eig"}});
    fields_.push_back({n + "_im", "1", doc + ", imaginary parts", {3}, {"eig"}});
    fields_.push_back({n + "_lmax", "1", doc + ", largest modulus", {}});
  };
  fields_.push_back({"y_f", "m", "eq. 13 final height estimate from the perturbed apex", {}});
  fields_.push_back({"ctrb_rank", "1", "rank of the controllability matrix of (A, B)", {}});
  fields_.push_back({"ctrb_sigma_min", "1", "its smallest singular value", {}});
  // Rows and columns of the eq. 7 matrices are the reduced state [phi, xdot, phidot].
  const std::vector<std::string> x = {"phi", "xdot", "phidot"};
  fields_.push_back({"A",
                     "1",
                     "reduced Jacobian A of eq. 7 at S* (row-major)",
                     {3, 3},
                     {"posture_row", "posture_col"},
                     {x, x}});
  fields_.push_back(
      {"B", "1", "reduced input Jacobian B_gamma of eq. 7 at S*", {3}, {"posture_row"}, {x}});
  fields_.push_back({"b_y", "m/rad", "dy_{k+1}/dgamma at S* (0 by eq. 7)", {}});
  eig("open", "open-loop eigenvalues of A");
  fields_.push_back(
      {"k_deadbeat", "1", "dead-beat gain K (gamma = -K X)", {3}, {"posture_col"}, {x}});
  fields_.push_back({"k_lqr", "1", "DLQR gain K of eq. 11", {3}, {"posture_col"}, {x}});
  fields_.push_back({"lqr_p",
                     "1",
                     "DLQR Riccati solution P of eq. 12 (row-major)",
                     {3, 3},
                     {"posture_row", "posture_col"},
                     {x, x}});
  fields_.push_back({"riccati_residual", "1", "max |rhs(P) - P| of eq. 12", {}});
  for (const char* m : {"deadbeat", "lqr"}) {
    const std::string s = m;
    eig("cl_" + s + "_nominal", "A - B K at S* (" + s + ")");
    eig("cl_" + s + "_final_without",
        "A_f - B_f K_0 at S_f*, gain designed at S* (" + s + ", no final-point estimate)");
    eig("cl_" + s + "_final_with", "A_f - B_f K_f at S_f*, gain designed at S_f* (" + s + ")");
    fields_.push_back(
        {"k_" + s + "_final", "1", "gain designed at S_f* (" + s + ")", {3}, {"posture_col"}, {x}});
  }
}

Status VppControlAnalysis::Compute(const PointContext& ctx, const PointOutput& out) const {
  const models::Model& m = ctx.model;
  FieldWriter fw(fields_, out);              // fields in declaration order, each length checked
  auto put = [&fw](const control::Mat& M) {  // a row-major matrix (or a row / column vector)
    const FieldSpan f = fw.Next(size_t(M.size()));
    for (Eigen::Index i = 0; i < M.rows(); ++i)
      for (Eigen::Index j = 0; j < M.cols(); ++j) f[size_t(i * M.cols() + j)] = M(i, j);
  };
  auto put_eig = [&fw](const control::Mat& M) {
    auto v = Eig(M);
    const FieldSpan re = fw.Next(3), im = fw.Next(3);
    for (size_t i = 0; i < 3; ++i) {
      re[i] = v[i].real();
      im[i] = v[i].imag();
    }
    fw.Scalar(std::abs(v[0]));
  };
  const models::Vec s0 = InitialState(m, ctx.params);
  const double y_f = control::FinalHeightEstimate(m, s0);
  fw.Scalar(y_f);
  control::VppLinearisation L0 = control::LineariseVpp(m, y_design_, d_.newton);
  if (!L0.status.ok()) return L0.status;
  const control::Controllability c = control::CheckControllability(L0.A, L0.B, d_.rank_tol);
  fw.Scalar(c.rank);
  fw.Scalar(c.sigma_min);
  put(L0.A);
  put(L0.B);
  fw.Scalar(L0.B4(0, 0));
  put_eig(L0.A);
  if (!c.controllable) return Status::Fail(Outcome::kNotControllable, "(A, B) not controllable");
  control::Mat Kdb, Klqr;
  Status s = control::DeadBeatGain(L0.A, L0.B, d_.rank_tol, &Kdb);
  if (!s.ok()) return s;
  Eigen::Vector3d w(d_.w_phi, d_.w_xdot, d_.w_phidot);
  const control::Mat W = w.asDiagonal();
  control::DlqrResult lq = control::Dlqr(L0.A, L0.B, W.transpose() * W, d_.lqr);
  put(Kdb);
  if (!lq.status.ok()) return lq.status;
  Klqr = lq.K;
  put(Klqr);
  put(lq.P);
  fw.Scalar(lq.residual);
  control::VppLinearisation Lf = control::LineariseVpp(m, y_f, d_.newton);
  for (int k = 0; k < 2; ++k) {
    const control::Mat& K0 = k == 0 ? Kdb : Klqr;
    put_eig(L0.A - L0.B * K0);
    if (!Lf.status.ok()) return Lf.status;
    put_eig(Lf.A - Lf.B * K0);
    control::VppDesign d = d_;
    d.method = k == 0 ? control::VppDesign::kDeadBeat : control::VppDesign::kLqr;
    control::Mat Kf;
    Status sf = control::DesignGain(d, Lf.A, Lf.B, &Kf);
    if (!sf.ok()) return sf;
    put_eig(Lf.A - Lf.B * Kf);
    put(Kf);
  }
  fw.Done();
  return Status::Ok();
}

AnalysisEntry VppControlAnalysis::Entry() {
  return {"vpp_control",
          "TSLIP event-based VPP control: dead-beat and DLQR gains, closed-loop eigenvalues "
          "with and without the eq. 13 final-fixed-point estimate",
          [](const models::ModelEntry& e) {
            ParamTable t = StateKeys(e);
            for (const ParamSpec& p : control::VppDesignKeys()) t.push_back(p);
            return t;
          },
          [](const ParamSet& base, const models::Model&, const std::string&) {
            return std::unique_ptr<Analysis>(
                new VppControlAnalysis(control::VppDesign::FromParams(base), base.Get("y_design")));
          },
          models::Capability::kVppPosture};
}

}  // namespace hopstab::analyses
