// The collocation NLP of the optimal hop: exact derivatives against finite differences, and
// an optimal hop that the hybrid simulator, playing its force back, carries from the
// optimiser's apex back to that apex.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <random>

#include "packages/moving_mass/trajopt_hop.hpp"

namespace hopstab::control {
namespace {

using models::MovingMassModel;
using models::MovingMassParams;

MovingMassParams Params(int springs) {
  MovingMassParams p;
  if (springs == 1) {
    p.springs = 1;
    p.k_p = 0.0;
    p.c_p = 5.0;
  }
  return p;
}

hybrid::IntegratorOptions Integrator() {
  hybrid::IntegratorOptions o;
  o.rtol = o.atol = 1e-11;
  o.max_step = 1e-3;
  return o;
}

TEST(TrajOpt, ExactDerivativesMatchFiniteDifferences) {
  for (int springs : {1, 2}) {
    const MovingMassModel model(Params(springs), Integrator());
    TrajOptOptions opt;
    opt.n_flight = 4;
    opt.n_stance = 3;
    const HopTranscription tr(model.mm(), 0.3, opt);
    OptimalHop g = InitialGuess(model, 0.3, opt);
    ASSERT_TRUE(g.status.ok()) << g.status.message;
    std::vector<double> v = tr.Pack(g);
    std::mt19937 rng(7);
    std::normal_distribution<double> nd(0.0, 0.05);
    for (double& x : v) x += nd(rng) * std::max(1.0, std::fabs(x));  // exercise every term
    const int n = tr.NumVars(), m = tr.NumCons();
    // Jacobian.
    std::vector<double> jv(tr.NnzJac());
    tr.JacobianValues(v.data(), jv.data());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n), Jfd(m, n);
    for (int e = 0; e < tr.NnzJac(); ++e) J(tr.JacRows()[e], tr.JacCols()[e]) += jv[e];
    std::vector<double> gp(m), gm(m);
    const double h = 1e-6;
    for (int j = 0; j < n; ++j) {
      std::vector<double> vp = v, vm = v;
      vp[j] += h;
      vm[j] -= h;
      tr.Constraints(vp.data(), gp.data());
      tr.Constraints(vm.data(), gm.data());
      for (int i = 0; i < m; ++i) Jfd(i, j) = (gp[i] - gm[i]) / (2 * h);
    }
    // The constraints are at most bilinear: central differences are exact up to rounding.
    EXPECT_LT((J - Jfd).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, J.cwiseAbs().maxCoeff()))
        << "springs " << springs;
    // Gradient of the objective.
    std::vector<double> grad(n);
    tr.Gradient(v.data(), grad.data());
    for (int j = 0; j < n; ++j) {
      std::vector<double> vp = v, vm = v;
      vp[j] += h;
      vm[j] -= h;
      const double fd = (tr.Objective(vp.data()) - tr.Objective(vm.data())) / (2 * h);
      ASSERT_NEAR(grad[j], fd, 1e-6 * std::max(1.0, std::fabs(fd))) << j;
    }
    // Hessian of the Lagrangian vs differences of its gradient.
    std::vector<double> lam(m);
    for (double& l : lam) l = nd(rng) * 10;
    const double sigma = 0.7;
    std::vector<double> hv(tr.NnzHess());
    tr.HessianValues(v.data(), sigma, lam.data(), hv.data());
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    for (int e = 0; e < tr.NnzHess(); ++e) {
      const int r = tr.HessRows()[e], c = tr.HessCols()[e];
      ASSERT_GE(r, c);  // lower triangle
      H(r, c) += hv[e];
      if (r != c) H(c, r) += hv[e];
    }
    auto lagrad = [&](const std::vector<double>& x) {
      std::vector<double> gr(n), jx(tr.NnzJac());
      tr.Gradient(x.data(), gr.data());
      tr.JacobianValues(x.data(), jx.data());
      Eigen::VectorXd out = sigma * Eigen::Map<Eigen::VectorXd>(gr.data(), n);
      for (int e = 0; e < tr.NnzJac(); ++e) out[tr.JacCols()[e]] += lam[tr.JacRows()[e]] * jx[e];
      return out;
    };
    Eigen::MatrixXd Hfd(n, n);
    for (int j = 0; j < n; ++j) {
      std::vector<double> vp = v, vm = v;
      vp[j] += h;
      vm[j] -= h;
      Hfd.col(j) = (lagrad(vp) - lagrad(vm)) / (2 * h);
    }
    EXPECT_LT((H - Hfd).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, H.cwiseAbs().maxCoeff()))
        << "springs " << springs;
  }
}

TEST(TrajOpt, OptimalHopReturnsToItsApexInTheHybridSimulator) {
  for (int springs : {2, 1}) {
    const MovingMassModel model(Params(springs), Integrator());
    TrajOptOptions opt;
    const auto t0 = std::chrono::steady_clock::now();
    const OptimalHop hop = SolveOptimalHop(model, 0.3, opt);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(hop.status.ok()) << hop.status.message;
    const HopMetrics hm = Evaluate(model.mm(), hop);
    std::printf(
        "springs %d: cost %.4g N^2s, F_max %.1f N, E_mech %.3f J, hop %.3f s, "
        "actuation %.1f ms, %d iterations, %.2f s\n",
        springs, hop.cost, hm.f_max, hm.e_mech, hm.hop_time, 1e3 * hm.actuation_time,
        hop.iterations, secs);
    EXPECT_LT(hop.max_violation, 1e-6);
    EXPECT_LE(hm.f_max, model.params().u_max + 1e-6);
    // Periodic hop: the actuator's net work equals the hop's losses, which are positive.
    EXPECT_GT(hm.act_work, 0.0);
    // Play the force back from the optimiser's apex.
    auto pb = std::make_shared<models::Playback>(MakePlayback(hop));
    const auto played = model.With(pb);
    const models::Vec s0 = ApexSection(hop);
    EXPECT_NEAR(model.mm().FootHeight(hop.phases[0].x[0]), 0.3, 1e-9);
    const models::MapResult r = played->Map(s0, models::Vec(0));
    ASSERT_TRUE(r.status.ok()) << r.status.message << " " << OutcomeName(r.status.code);
    std::printf("  apex: optimiser %.6f m, simulated %.6f m; delta %.3g / %.3g\n", s0[0], r.next[0],
                s0[3], r.next[3]);
    // Hermite-Simpson with 30 / 20 segments: the apex height agrees to well below a
    // millimetre (the discretisation error of the collocation, see docs/performance).
    EXPECT_NEAR(r.next[0], s0[0], 5e-4);
    EXPECT_NEAR(r.extras[MovingMassModel::kActWork], hm.act_work, 0.02 * hm.act_work);
  }
}

}  // namespace
}  // namespace hopstab::control
