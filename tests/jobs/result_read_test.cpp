// The result-file reader against damaged files (issue 18): every single-bit change anywhere in
// a sealed file is refused with one line naming it, as is every truncation; a file of another
// layout is told apart from the job's; temporaries never reuse a name.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "common/status.hpp"
#include "io/file_seal.hpp"
#include "io/result_file.hpp"
#include "io/side_files.hpp"

namespace hopstab::io {
namespace {
namespace fs = std::filesystem;

std::string TempPath(const std::string& name) {
  return (fs::temp_directory_path() /
          ("hopstab-read-test-" + std::to_string(getpid()) + "-" + name))
      .string();
}

ResultLayout SmallLayout() {
  ResultLayout L;
  L.job_name = "read_test";
  L.analysis = "map";
  L.model = "slip";
  L.job_hash = "0123456789abcdef";
  L.canonical = "job.name = read_test\n";
  L.grid_mode = "cartesian";
  L.shape = {3, 2};
  for (std::uint64_t len : {3, 2}) {
    AxisLayout ax;
    ax.name = "axis" + std::to_string(L.axes.size());
    ax.key = "model." + ax.name;
    ax.units = "m";
    for (std::uint64_t i = 0; i < len; ++i) ax.values.push_back(0.5 * double(i));
    L.axes.push_back(ax);
  }
  FieldLayout speed, vec;
  speed.name = "speed";
  speed.units = "m/s";
  vec.name = "vec";
  vec.units = "1";
  vec.shape = {2};
  L.fields = {speed, vec};
  L.options["integrator"] = {{"rtol", 1e-8}};
  return L;
}

std::string WriteSmall(const std::string& name) {
  const ResultLayout L = SmallLayout();
  ResultData D;
  D.status = {0, 0, 1, 0, -1, 0};
  D.fields = {{1, 2, 3, 4, 5, 6}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}};
  Provenance P;
  P.text["state"] = "complete";
  P.numbers["threads"] = 2;
  const std::string path = TempPath(name);
  WriteResultFile(path, L, D, P);
  return path;
}

std::vector<char> Bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
void Put(const std::string& path, const std::vector<char>& b) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(b.data(), std::streamsize(b.size()));
}

// What a refusal must look like: a RuntimeFailure, one line, naming the file.
void ExpectRefused(const std::string& path, const std::string& what) {
  ResultLayout L;
  ResultData D;
  Provenance P;
  try {
    ReadResultFile(path, &L, &D, &P);
    ADD_FAILURE() << what << ": accepted";
  } catch (const RuntimeFailure& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << what << ": " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << what << ": " << m;
  }
}

TEST(ResultRead, SealedFileReadsBackAndItsSealIsText) {
  const std::string path = WriteSmall("ok.h5");
  const std::vector<char> b = Bytes(path);
  ASSERT_GT(b.size(), kSealBytes);
  const std::string head(b.data(), 15);
  EXPECT_EQ(head, "hopstab-seal 1\n");
  EXPECT_EQ(std::string(b.data() + kSealBytes + 1, 3), "HDF");  // superblock after the block
  ResultLayout L;
  ResultData D;
  Provenance P;
  ReadResultFile(path, &L, &D, &P);
  EXPECT_EQ(D.status, (std::vector<std::int8_t>{0, 0, 1, 0, -1, 0}));
  ASSERT_EQ(D.fields.size(), 2u);
  EXPECT_EQ(D.fields[1].size(), 12u);
  EXPECT_EQ(L.fields[1].shape, (std::vector<std::uint64_t>{2}));
  EXPECT_EQ(L.fields[1].name, SmallLayout().fields[1].name);
  fs::remove(path);
}

// CRC-32 detects every single-bit error, so this holds for every byte, not most: one bit of
// each byte of the file is flipped in turn (the bit varies with the offset), and every bit of
// the seal block itself (its text is parsed, so it gets all eight: a case flip of a hex digit
// must not pass for the same digit).
TEST(ResultRead, EverySingleBitFlipAnywhereIsRefused) {
  const std::string path = WriteSmall("flip_src.h5");
  const std::vector<char> good = Bytes(path);
  const std::string damaged = TempPath("flipped.h5");
  size_t refused = 0, tried = 0;
  for (size_t k = 0; k < good.size() + 7 * kSealBytes; ++k) {
    const size_t i = k < 8 * kSealBytes ? k / 8 : k - 7 * kSealBytes;
    const int bit = k < 8 * kSealBytes ? int(k % 8) : int(i % 8);
    ++tried;
    std::vector<char> b = good;
    b[i] = char(b[i] ^ (1 << bit));
    Put(damaged, b);
    ResultLayout L;
    ResultData D;
    Provenance P;
    try {
      ReadResultFile(damaged, &L, &D, &P);
      ADD_FAILURE() << "a flip of bit " << bit << " of byte " << i << " was accepted";
    } catch (const RuntimeFailure& e) {
      ++refused;
      if (i % 4096 == 0) {
        EXPECT_NE(std::string(e.what()).find(damaged), std::string::npos);
      }
    }
  }
  EXPECT_EQ(refused, tried);
  EXPECT_EQ(tried, good.size() + 7 * kSealBytes);
  fs::remove(path);
  fs::remove(damaged);
}

// Fields larger than the child read's 4 MB buffer (a 1200 x 1200 grid: 11.5 MB per scalar, a
// 3-vector field read in slabs of 436 rows, the last one short) read back exactly: the child
// reads them slab by slab and drops them, and any slip in its selections is a refusal.
TEST(ResultRead, FieldsLargerThanTheChildReadsBufferReadBack) {
  ResultLayout L = SmallLayout();
  L.shape = {1200, 1200};
  for (AxisLayout& ax : L.axes) {
    ax.values.clear();
    for (int i = 0; i < 1200; ++i) ax.values.push_back(double(i));
  }
  L.fields[1].shape = {3};
  const std::uint64_t n = L.points();
  ResultData D;
  D.status.assign(n, 0);
  D.fields = {std::vector<double>(n), std::vector<double>(3 * n)};
  for (std::uint64_t i = 0; i < n; ++i) {
    D.fields[0][i] = double(i) * 0.5;
    for (int c = 0; c < 3; ++c) D.fields[1][3 * i + c] = double(i) + 0.25 * c;
  }
  const std::string path = TempPath("large.h5");
  WriteResultFile(path, L, D, {});
  ResultLayout L2;
  ResultData D2;
  Provenance P2;
  ReadResultFile(path, &L2, &D2, &P2, true);
  EXPECT_EQ(D2.status, D.status);
  ASSERT_EQ(D2.fields.size(), 2u);
  EXPECT_EQ(D2.fields[0], D.fields[0]);
  EXPECT_EQ(D2.fields[1], D.fields[1]);
  fs::remove(path);
}

TEST(ResultRead, TruncationsAndExtensionsAreRefused) {
  const std::string path = WriteSmall("trunc_src.h5");
  const std::vector<char> good = Bytes(path);
  const std::string damaged = TempPath("truncated.h5");
  for (size_t n : {size_t(0), size_t(7), size_t(100), size_t(kSealBytes), size_t(kSealBytes + 8),
                   good.size() / 2, good.size() - 1}) {
    Put(damaged, std::vector<char>(good.begin(), good.begin() + std::ptrdiff_t(n)));
    ExpectRefused(damaged, "truncated to " + std::to_string(n));
  }
  std::vector<char> longer = good;
  longer.push_back('\0');
  Put(damaged, longer);
  ExpectRefused(damaged, "one byte appended");
  fs::remove(path);
  fs::remove(damaged);
}

TEST(SideFiles, TemporariesAreNewFilesNeverAPlantedName) {
  const std::string base = TempPath("out.h5.tmp");
  const std::string victim = TempPath("victim");
  Put(victim, {'x'});
  fs::create_symlink(victim, base);  // the old fixed name, planted
  const std::string a = CreateUniqueTemp(base), b = CreateUniqueTemp(base);
  EXPECT_NE(a, b);
  EXPECT_NE(a, base);
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(a)));
  EXPECT_EQ(Bytes(victim), std::vector<char>{'x'});
  EXPECT_THROW(OpenSideFile(base), RuntimeFailure);  // a symlink is refused, not followed
  for (const std::string& p : {a, b, base, victim}) fs::remove(p);
}

}  // namespace
}  // namespace hopstab::io
