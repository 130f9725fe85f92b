// The result file written in place (io/result_image.hpp) against the file written whole
// (WriteResultFile, the independent path): the same arrays give the same datasets, NaN where
// no value was computed, and a seal that the full-reading check accepts. The seal taken from
// the blocks' CRCs is checked against zlib's CRC of the whole file read back.
#include "io/result_image.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "../support/temp_dir_test.hpp"
#include "common/errors.hpp"
#include "common/status.hpp"
#include "io/file_seal.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::io {
namespace {
namespace fs = std::filesystem;

// A zip grid of n points with a scalar field and a 3-vector field.
ResultLayout MakeLayout(std::uint64_t n) {
  ResultLayout L;
  L.job_name = "image_test";
  L.analysis = "map";
  L.model = "slip";
  L.job_hash = "00112233445566ff";
  L.canonical = "[job]\nname = image_test\n";
  L.grid_mode = "zip";
  L.shape = {n};
  AxisLayout ax;
  ax.name = "a";
  ax.key = "model.a";
  ax.units = "m";
  ax.spec = "linspace(0, 1, n)";
  for (std::uint64_t i = 0; i < n; ++i) ax.values.push_back(double(i));
  L.axes.push_back(ax);
  FieldLayout s;
  s.name = "speed";
  s.units = "m/s";
  s.doc = "a scalar";
  L.fields.push_back(s);
  FieldLayout v;
  v.name = "vec";
  v.units = "1";
  v.doc = "a 3-vector";
  v.shape = {3};
  L.fields.push_back(v);
  return L;
}

Provenance Prov() {
  Provenance p;
  p.text["state"] = "complete";
  return p;
}

class ImageTest : public test_support::TempDirTest {
 protected:
  ImageTest() : TempDirTest("hopstab_image_") {}

  // Status: every 7th point pending, every 5th failed, the rest ok; values i and 10 i + c.
  void Fill(std::uint64_t n) {
    status_.assign(n, std::int8_t(Outcome::kOk));
    speed_.assign(n, 0.0);
    vec_.assign(3 * n, 0.0);
    for (std::uint64_t i = 0; i < n; ++i) {
      if (i % 7 == 3) {
        status_[i] = std::int8_t(Outcome::kPending);
        continue;  // a pending point's values are never written: the arrays hold 0 there
      }
      if (i % 5 == 1) status_[i] = std::int8_t(Outcome::kNoApex);
      speed_[i] = double(i) + 0.25;
      for (int c = 0; c < 3; ++c) vec_[3 * i + c] = 10.0 * double(i) + c;
    }
  }
  // The same contents as WriteResultFile gets them: NaN where pending.
  ResultData Whole() const {
    ResultData d;
    d.status = status_;
    d.fields = {speed_, vec_};
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::uint64_t i = 0; i < status_.size(); ++i)
      if (status_[i] == std::int8_t(Outcome::kPending)) {
        d.fields[0][i] = nan;
        for (int c = 0; c < 3; ++c) d.fields[1][3 * i + c] = nan;
      }
    return d;
  }

  std::vector<std::int8_t> status_;
  std::vector<double> speed_, vec_;
};

bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), 8 * a.size()) == 0;
}

TEST_F(ImageTest, InPlaceFileHasTheDatasetsOfTheWholeWrite) {
  // Three blocks and a partial fourth; blocks written out of order, one twice, one left to
  // Commit.
  const std::uint64_t n = 3 * ResultImage::kBlockPoints + 123;
  const ResultLayout L = MakeLayout(n);
  Fill(n);
  const std::string in_place = Path("in_place.h5"), whole = Path("whole.h5");
  ResultImage image;
  std::string why;
  ASSERT_TRUE(image.Create(in_place, L, jobs::EmptyStatus(L), &why)) << why;
  ASSERT_EQ(image.blocks(), 4u);
  const double* fields[] = {speed_.data(), vec_.data()};
  image.WriteBlock(2, fields, status_.data());
  image.WriteBlock(0, fields, status_.data());
  speed_[5] = -1.0;  // a value changed after its block was written: the rewrite must win
  image.WriteBlock(0, fields, status_.data());
  image.Sync();
  EXPECT_TRUE(image.written(0) && image.written(2));
  EXPECT_FALSE(image.written(1) || image.written(3));
  image.Commit(fields, status_, Prov());
  EXPECT_FALSE(image.active());
  EXPECT_TRUE(fs::exists(in_place));
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path() << " left behind";

  WriteResultFile(whole, L, Whole(), Prov());
  ResultLayout La, Lb;
  ResultData a, b;
  Provenance pa, pb;
  ReadResultFile(in_place, &La, &a, &pa, true);  // checks the seal, reading every byte
  ReadResultFile(whole, &Lb, &b, &pb, true);
  EXPECT_EQ(a.status, b.status);
  ASSERT_EQ(a.fields.size(), 2u);
  EXPECT_TRUE(SameBits(a.fields[0], b.fields[0]));
  EXPECT_TRUE(SameBits(a.fields[1], b.fields[1]));
  EXPECT_EQ(a.fields[0][5], -1.0);
  EXPECT_TRUE(std::isnan(a.fields[0][3]) && std::isnan(a.fields[1][3 * 3 + 2]));  // pending
  EXPECT_EQ(a.fields[1][3 * 11 + 2], 112.0);  // failed points keep what they hold
  EXPECT_EQ(pa.text["state"], "complete");
}

TEST_F(ImageTest, BlocksLargerThanTheStagingBufferAreWrittenInPieces) {
  // 100 doubles per point: a block is 409,600 doubles, past the 131,072 staged at a time,
  // and the pieces end inside a point (131,072 / 100 = 1310.72); pending points straddle them.
  const std::uint64_t n = 5000, per = 100;
  ResultLayout L = MakeLayout(n);
  L.fields.resize(1);
  L.fields[0].shape = {per};
  std::vector<std::int8_t> status(n, std::int8_t(Outcome::kOk));
  std::vector<double> values(n * per);
  for (std::uint64_t i = 0; i < n; ++i)
    for (std::uint64_t c = 0; c < per; ++c) values[i * per + c] = double(i) + 1e-3 * double(c);
  for (std::uint64_t i : {1310u, 1311u, 2621u, 4095u, 4096u, 4999u}) {
    status[i] = std::int8_t(Outcome::kPending);
    for (std::uint64_t c = 0; c < per; ++c) values[i * per + c] = 0.0;  // never written
  }
  ResultImage image;
  std::string why;
  ASSERT_TRUE(image.Create(Path("big_points.h5"), L, jobs::EmptyStatus(L), &why)) << why;
  const double* fields[] = {values.data()};
  image.Commit(fields, status, Prov());
  ResultLayout La;
  ResultData a;
  Provenance pa;
  ReadResultFile(Path("big_points.h5"), &La, &a, &pa, true);
  ASSERT_EQ(a.fields.size(), 1u);
  for (std::uint64_t i = 0; i < n; ++i)
    for (std::uint64_t c = 0; c < per; ++c) {
      const double got = a.fields[0][i * per + c];
      if (status[i] == std::int8_t(Outcome::kPending))
        ASSERT_TRUE(std::isnan(got)) << i << " " << c;
      else
        ASSERT_EQ(got, double(i) + 1e-3 * double(c)) << i << " " << c;
    }
}

TEST_F(ImageTest, SealFromKnownCrcsEqualsTheSealFromReadingEverything) {
  // zlib's CRC of a range read back stands in for what a writer computed from memory.
  const std::string p = Path("seal.h5");
  WriteResultFile(
      p, MakeLayout(5000),
      [&] {
        Fill(5000);
        return Whole();
      }(),
      Prov());
  std::ifstream in(p, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const std::string first_seal = bytes.substr(0, kSealBytes);
  KnownCrc k{1000, 20000, 0};
  k.crc =
      std::uint32_t(crc32(0, reinterpret_cast<const Bytef*>(bytes.data()) + k.offset, k.length));
  SealFile(p, {k});
  std::ifstream again(p, std::ios::binary);
  std::string resealed((std::istreambuf_iterator<char>(again)), std::istreambuf_iterator<char>());
  EXPECT_EQ(resealed.substr(0, kSealBytes), first_seal);
  // A wrong known CRC gives a seal that the full check refuses.
  k.crc ^= 1;
  SealFile(p, {k});
  const int fd = ::open(p.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  EXPECT_THROW(VerifySeal(fd, p), RuntimeFailure);
  ::close(fd);
}

TEST_F(ImageTest, NoRoomLeavesNothingBehind) {
  // A file-size limit below the file: Create says no and removes its temporary.
  const ResultLayout L = MakeLayout(100000);
  struct rlimit old;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  struct rlimit low = old;
  low.rlim_cur = 100000;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &low), 0);
  ResultImage image;
  std::string why;
  const bool made = image.Create(Path("big.h5"), L, jobs::EmptyStatus(L), &why);
  setrlimit(RLIMIT_FSIZE, &old);
  EXPECT_FALSE(made);
  EXPECT_NE(why.find("file-size"), std::string::npos) << why;
  EXPECT_FALSE(image.active());
  EXPECT_TRUE(fs::is_empty(dir_));
}

}  // namespace
}  // namespace hopstab::io
