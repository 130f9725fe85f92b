// The TSLIP smoke jobs end to end through the CLI: each finishes with exit 0 in under 30 s on
// 2 threads, and the stability smoke file holds the paper's lambda_max = 0.865 at
// [k~, mu, r_VPP] = [10, 0.5, 0.08 m] (Sharbafi et al., sec. III-A).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "io/result_file.hpp"

namespace hopstab {
namespace {
namespace fs = std::filesystem;

fs::path OutDir() {
  fs::path d = fs::temp_directory_path() / ("tslip_smoke_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

double RunJob(const std::string& job, const fs::path& out, int* rc) {
  const std::string cmd = std::string(HOPSTAB_BINARY) + " run " + HOPSTAB_SOURCE_DIR +
                          "/jobs/smoke/" + job + ".ini --threads 2 --quiet --output " +
                          out.string() + " > /dev/null 2>&1";
  const auto t0 = std::chrono::steady_clock::now();
  *rc = std::system(cmd.c_str());
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(TslipSmokeJobs, EachRunsUnder30sAndStabilityHoldsThePapersLambda) {
  if (!fs::exists(HOPSTAB_BINARY)) GTEST_SKIP() << "no hopstab binary at " << HOPSTAB_BINARY;
  const fs::path dir = OutDir();
  for (const char* job :
       {"tslip_stability", "tslip_response", "tslip_robustness", "tslip_vpp_control"}) {
    int rc = -1;
    const fs::path out = dir / (std::string(job) + ".h5");
    const double wall = RunJob(job, out, &rc);
    EXPECT_EQ(rc, 0) << job;
    EXPECT_LT(wall, 30.0) << job;
    ASSERT_TRUE(fs::exists(out)) << job;
  }
  io::ResultLayout L;
  io::ResultData D;
  io::Provenance P;
  io::ReadResultFile((dir / "tslip_stability.h5").string(), &L, &D, &P);
  // Locate the point (k~, mu, r_vpp) = (10, 0.5, 0.08) in the cartesian grid (row-major).
  std::vector<size_t> idx;
  const std::vector<std::pair<std::string, double>> want = {
      {"model.k_tilde", 10}, {"model.mu", 0.5}, {"model.r_vpp", 0.08}};
  ASSERT_EQ(L.axes.size(), want.size());
  for (size_t a = 0; a < want.size(); ++a) {
    ASSERT_EQ(L.axes[a].key, want[a].first);
    size_t i = 0;
    while (i < L.axes[a].values.size() && std::fabs(L.axes[a].values[i] - want[a].second) > 1e-12)
      ++i;
    ASSERT_LT(i, L.axes[a].values.size());
    idx.push_back(i);
  }
  size_t p = 0;
  for (size_t a = 0; a < idx.size(); ++a) p = p * L.axes[a].values.size() + idx[a];
  size_t f = 0;
  while (f < L.fields.size() && L.fields[f].name != "lambda_max") ++f;
  ASSERT_LT(f, L.fields.size());
  EXPECT_EQ(D.status[p], 0);
  EXPECT_NEAR(D.fields[f][p], 0.865, 1e-3);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hopstab
