// A journal of references' values, read from the file its header names
// (jobs/journal_values.hpp): matched against each record's CRC, and nothing taken from a file
// that is not the plain file beside the journal, is cut short, or lies.
#include "jobs/journal_values.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "../support/temp_dir_test.hpp"

namespace hopstab::jobs {
namespace {
namespace fs = std::filesystem;

class JournalValuesTest : public test_support::TempDirTest {
 protected:
  JournalValuesTest() : TempDirTest("hopstab_values_") {}
  void SetUp() override {
    TempDirTest::SetUp();
    layout_.shape = {10};
    io::FieldLayout f;
    f.name = "a";
    layout_.fields.push_back(f);
    header_.job_hash = "0123456789abcdef";
    header_.payload = 1;
    header_.points = 10;
    header_.values_file = "values";
    header_.field_offsets = {16};
    // The values file: 16 bytes of anything, then point i's value 10 i + 0.5.
    std::vector<double> v(2 + 10);
    for (int i = 0; i < 10; ++i) v[2 + i] = 10.0 * i + 0.5;
    std::ofstream((dir_ / "values").string(), std::ios::binary)
        .write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 8));
    for (std::uint64_t i = 0; i < 10; i += 3) {
      const double x = 10.0 * double(i) + 0.5;
      records_.push_back({i, 0, io::Journal::ReferenceCrc(i, 0, &x, 1)});
    }
  }
  std::vector<std::uint64_t> Resolve() {
    std::vector<std::uint64_t> got;
    ResolveReferences(ValuesFile((dir_ / "j").string(), header_), header_, layout_, records_,
                      [&](std::uint64_t i, std::int32_t, const double* p) {
                        EXPECT_EQ(p[0], 10.0 * double(i) + 0.5);
                        got.push_back(i);
                      });
    return got;
  }

  io::ResultLayout layout_;
  io::JournalHeader header_;
  std::vector<JournalReference> records_;
};

TEST_F(JournalValuesTest, RecordsWhoseValuesMatchAreTaken) {
  EXPECT_EQ(Resolve(), (std::vector<std::uint64_t>{0, 3, 6, 9}));
}

TEST_F(JournalValuesTest, AWrongValueOrStatusIsNotTaken) {
  records_[1].status = 5;          // point 3
  records_[2].crc ^= 1;            // point 6
  records_.push_back({42, 0, 0});  // beyond the grid
  EXPECT_EQ(Resolve(), (std::vector<std::uint64_t>{0, 9}));
}

TEST_F(JournalValuesTest, AFileCutShortGivesOnlyWhatItHolds) {
  fs::resize_file(dir_ / "values", 16 + 8 * 5 + 3);  // points 0-4 and part of point 5
  EXPECT_EQ(Resolve(), (std::vector<std::uint64_t>{0, 3}));
  header_.field_offsets = {std::uint64_t(1) << 62};  // far beyond the end
  EXPECT_EQ(Resolve(), (std::vector<std::uint64_t>{}));
}

TEST_F(JournalValuesTest, NeitherASymlinkNorAFifoIsRead) {
  fs::rename(dir_ / "values", dir_ / "real");
  fs::create_symlink(dir_ / "real", dir_ / "values");
  EXPECT_EQ(Resolve(), (std::vector<std::uint64_t>{}));
  fs::remove(dir_ / "values");
  ASSERT_EQ(mkfifo((dir_ / "values").c_str(), 0600), 0);
  EXPECT_EQ(Resolve(), (std::vector<std::uint64_t>{}));  // and no hang on the open
  fs::remove(dir_ / "values");
  EXPECT_EQ(Resolve(), (std::vector<std::uint64_t>{}));  // gone
}

}  // namespace
}  // namespace hopstab::jobs
