// The result file writer: round trip, and the free-space estimate it checks before writing
// (an upper bound on the real file size, and not so loose that it refuses files that fit).
#include "io/result_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "common/status.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::io {
namespace {
namespace fs = std::filesystem;

// A cartesian n x m grid with `fields` scalar fields and one 3-vector field.
ResultLayout MakeLayout(std::uint64_t n, std::uint64_t m, int fields) {
  ResultLayout L;
  L.job_name = "estimate_test";
  L.analysis = "map";
  L.model = "slip";
  L.job_hash = "0123456789abcdef";
  L.canonical = "[job]\nname = estimate_test\n[grid]\nmodel.a = linspace(0, 1, n)\n";
  L.grid_mode = "cartesian";
  L.shape = {n, m};
  for (std::uint64_t len : {n, m}) {
    AxisLayout ax;
    ax.name = "axis" + std::to_string(L.axes.size());
    ax.key = "model." + ax.name;
    ax.units = "m";
    ax.spec = "linspace(0, 1, " + std::to_string(len) + ")";
    for (std::uint64_t i = 0; i < len; ++i) ax.values.push_back(double(i) / double(len));
    L.axes.push_back(ax);
  }
  for (int k = 0; k < fields; ++k)
    L.fields.push_back({"field_" + std::to_string(k), "m/s", "a scalar field", {}});
  L.fields.push_back({"vector", "1", "a 3-vector per point", {3}});
  L.options["integrator"] = {{"rtol", 1e-8}, {"atol", 1e-8}, {"max_steps", 1e5}};
  return L;
}

Provenance MakeProvenance() {
  Provenance p;
  p.text["created_utc"] = "2026-12-14T00:00:00Z";
  p.text["command"] = "hopstab run estimate_test.ini";
  p.numbers["threads"] = 2;
  return p;
}

struct Case {
  std::uint64_t n, m;
  int fields;
  bool computed;
};

class Estimate : public ::testing::TestWithParam<Case> {};

TEST_P(Estimate, BoundsTheRealFileSizeWithinAReasonableMargin) {
  const Case c = GetParam();
  const ResultLayout L = MakeLayout(c.n, c.m, c.fields);
  ResultData D = jobs::EmptyData(L);
  if (c.computed) {
    std::vector<double> payload(L.payload());
    for (std::uint64_t i = 0; i < L.points(); i += 2) {
      for (size_t k = 0; k < payload.size(); ++k) payload[k] = std::sin(double(i + k));
      jobs::ApplyRecord(L, i, std::int32_t(Outcome::kOk), payload.data(), &D);
    }
  }
  const Provenance P = MakeProvenance();
  const std::string path =
      (fs::temp_directory_path() / ("hopstab_estimate_" + std::to_string(getpid()) + ".h5"))
          .string();
  WriteResultFile(path, L, D, P);
  const std::uint64_t real = fs::file_size(path);
  const std::uint64_t estimate = EstimateFileBytes(L, D, P);
  // The raw data alone, computed independently of the estimate: status bytes, axes, fields.
  const std::uint64_t raw = L.points() + 8 * (c.n + c.m) +
                            (c.computed ? 8 * L.points() * std::uint64_t(c.fields + 3) : 0);
  EXPECT_GE(real, raw);
  EXPECT_GE(estimate, real) << "the estimate must bound the file";
  EXPECT_LE(estimate, real + real / 4 + 160 * 1024) << "the estimate refuses files that fit";

  ResultLayout L2;
  ResultData D2;
  Provenance P2;
  ReadResultFile(path, &L2, &D2, &P2);
  EXPECT_EQ(L2.job_hash, L.job_hash);
  EXPECT_EQ(D2.status, D.status);
  ASSERT_EQ(D2.fields.size(), D.fields.size());
  for (size_t k = 0; k < D.fields.size(); ++k)
    for (size_t i = 0; i < D.fields[k].size(); ++i) {
      if (std::isnan(D.fields[k][i]))
        EXPECT_TRUE(std::isnan(D2.fields[k][i]));
      else
        EXPECT_EQ(D2.fields[k][i], D.fields[k][i]);
    }
  fs::remove(path);
  // The writer's temporary (PATH.tmp.<host>.<pid>.<random>) is gone.
  for (const auto& e : fs::directory_iterator(fs::path(path).parent_path()))
    EXPECT_NE(e.path().string().rfind(path + ".tmp", 0), 0u) << e.path();
}

INSTANTIATE_TEST_SUITE_P(Layouts, Estimate,
                         ::testing::Values(Case{1, 1, 1, true}, Case{10, 10, 2, false},
                                           Case{60, 50, 14, true}, Case{200, 200, 14, true},
                                           Case{30, 40, 40, true}, Case{300, 300, 1, false}));

}  // namespace
}  // namespace hopstab::io
