// The result file writer: round trip, and the free-space estimate it checks before writing
// (an upper bound on the real file size, and not so loose that it refuses files that fit).
#include "io/result_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "common/status.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::io {
namespace {
namespace fs = std::filesystem;

// A field without dims, labels or the run-dependent flag.
FieldLayout Field(std::string name, std::string units, std::string doc,
                  std::vector<std::uint64_t> shape) {
  FieldLayout f;
  f.name = std::move(name);
  f.units = std::move(units);
  f.doc = std::move(doc);
  f.shape = std::move(shape);
  return f;
}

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
    L.fields.push_back(Field("field_" + std::to_string(k), "m/s", "a scalar field", {}));
  L.fields.push_back(Field("vector", "1", "a 3-vector per point", {3}));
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

// The xarray layout (docs/CONTRACTS.md "Result files"): named and unnamed trailing dims,
// labels and a run-dependent field survive a write + read (what merge and resume rely on),
// the run-dependent field is stored under /timings, and the file's field order is the
// layout's.
TEST(ResultFile, DimsLabelsAndTimingsRoundTrip) {
  ResultLayout L = MakeLayout(4, 3, 1);
  L.grid_mode = "cartesian";
  L.fields[1].dims = {"state"};
  L.fields[1].labels = {{"y", "xdot", "x"}};
  FieldLayout jac = Field("jacobian", "1", "rows and columns", {3, 3});
  jac.dims = {"state", "state_col"};
  jac.labels = {{"y", "xdot", "x"}, {}};
  L.fields.push_back(jac);
  FieldLayout cpu = Field("cpu_time", "s", "thread CPU time", {});
  cpu.run_dependent = true;
  L.fields.push_back(cpu);
  FieldLayout hist = Field("hist", "m", "unnamed trailing dimension", {2});  // -> hist_d0
  hist.run_dependent = true;
  L.fields.push_back(hist);
  ASSERT_EQ(CheckLayout(L), "");
  ResultData D = jobs::EmptyData(L);
  std::vector<double> payload(L.payload());
  for (size_t k = 0; k < payload.size(); ++k) payload[k] = 0.25 * double(k);
  jobs::ApplyRecord(L, 5, std::int32_t(Outcome::kOk), payload.data(), &D);
  const std::string path =
      (fs::temp_directory_path() / ("hopstab_dims_" + std::to_string(getpid()) + ".h5")).string();
  WriteResultFile(path, L, D, MakeProvenance());
  EXPECT_LE(fs::file_size(path), EstimateFileBytes(L, D, MakeProvenance()));
  ResultLayout L2;
  ResultData D2;
  ReadResultFile(path, &L2, &D2, nullptr);
  ASSERT_EQ(L2.fields.size(), L.fields.size());
  for (size_t k = 0; k < L.fields.size(); ++k) {
    const FieldLayout &a = L.fields[k], &b = L2.fields[k];
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.shape, a.shape) << a.name;
    EXPECT_EQ(b.run_dependent, a.run_dependent) << a.name;
    for (size_t d = 0; d < a.shape.size(); ++d) {
      EXPECT_EQ(b.dims[d], TrailingDimName(a, d)) << a.name;
      const std::vector<std::string> none;
      EXPECT_EQ(b.labels[d], d < a.labels.size() ? a.labels[d] : none) << a.name;
    }
    // Bit for bit (NaN where nothing was computed).
    ASSERT_EQ(D2.fields[k].size(), D.fields[k].size()) << a.name;
    EXPECT_EQ(std::memcmp(D2.fields[k].data(), D.fields[k].data(), 8 * D.fields[k].size()), 0)
        << a.name;
  }
  EXPECT_EQ(L2.fields[4].dims[0], "hist_d0");
  EXPECT_EQ(D2.status, D.status);
  fs::remove(path);
}

TEST(ResultFile, LayoutsThatCannotBeOneDatasetAreRefused) {
  ResultLayout L = MakeLayout(2, 2, 1);
  L.fields[1].dims = {"axis0"};  // a trailing dimension named like a grid axis
  EXPECT_NE(CheckLayout(L).find("'axis0' is both a grid axis and dimension"), std::string::npos)
      << CheckLayout(L);
  L.fields[1].dims = {"eig"};
  FieldLayout other = Field("other", "1", "", {4});
  other.dims = {"eig"};  // same name, another length
  L.fields.push_back(other);
  EXPECT_NE(CheckLayout(L).find("'eig' is both"), std::string::npos) << CheckLayout(L);
  L.fields.back().dims = {"field_0"};  // a dimension named like a field
  EXPECT_NE(CheckLayout(L).find("'field_0' is both a field and dimension"), std::string::npos)
      << CheckLayout(L);
  L.fields.back().dims = {"a", "b"};  // two names for one dimension
  EXPECT_NE(CheckLayout(L).find("names 2 dimensions for a shape of 1"), std::string::npos);
  L.fields.back().dims = {};
  L.fields.back().labels = {{"only", "three", "labels"}};
  EXPECT_NE(CheckLayout(L).find("3 labels for length 4"), std::string::npos) << CheckLayout(L);
  const std::string path =
      (fs::temp_directory_path() / ("hopstab_bad_" + std::to_string(getpid()) + ".h5")).string();
  EXPECT_THROW(WriteResultFile(path, L, jobs::EmptyData(L), MakeProvenance()), std::logic_error);
  EXPECT_FALSE(fs::exists(path));
}

}  // namespace
}  // namespace hopstab::io
