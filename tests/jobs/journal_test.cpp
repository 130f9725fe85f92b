// The completion journal: replay, torn-record recovery, refusal of another job's journal.
#include "io/journal.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/errors.hpp"

namespace hopstab::io {
namespace {
namespace fs = std::filesystem;

std::string TempPath(const char* name) {
  return (fs::temp_directory_path() / (std::string(name) + std::to_string(getpid()))).string();
}

TEST(Journal, ReplaysRecordsAndDropsATornTail) {
  const std::string p = TempPath("hopstab_journal_");
  fs::remove(p);
  JournalHeader h{"0123456789abcdef", 2, 100};
  {
    Journal j;
    j.Open(p, h, [](const JournalRecord&) { FAIL() << "new journal has no records"; });
    std::vector<char> buf;
    for (std::uint64_t i = 0; i < 10; ++i) {
      double v[2] = {double(i), -double(i)};
      j.Encode(i * 3, int(i % 2), v, &buf);
    }
    j.Append(buf);
    j.Sync();
  }
  // Simulate a kill in the middle of a record: append half a record of garbage.
  {
    std::ofstream f(p, std::ios::app | std::ios::binary);
    f.write("\x05\x00\x00\x00\x00\x00\x00\x00\x01\x02\x03", 11);
  }
  std::vector<std::uint64_t> seen;
  Journal j;
  j.Open(p, h, [&](const JournalRecord& r) {
    seen.push_back(r.index);
    EXPECT_EQ(r.payload[0], double(r.index / 3));
    EXPECT_EQ(r.payload[1], -double(r.index / 3));
    EXPECT_EQ(r.status, int(r.index / 3 % 2));
  });
  ASSERT_EQ(seen.size(), 10u);
  EXPECT_EQ(seen.back(), 27u);
  // The torn tail was truncated: the file is header + 10 whole records.
  EXPECT_EQ(fs::file_size(p), 64u + 10 * j.record_size());
  j.Close();
  fs::remove(p);
}

TEST(Journal, RefusesAnotherJobsJournal) {
  const std::string p = TempPath("hopstab_journal2_");
  fs::remove(p);
  {
    Journal j;
    j.Open(p, {"aaaaaaaaaaaaaaaa", 1, 10}, [](const JournalRecord&) {});
  }
  Journal j;
  EXPECT_THROW(j.Open(p, {"bbbbbbbbbbbbbbbb", 1, 10}, [](const JournalRecord&) {}), OutputConflict);
  fs::remove(p);
}

TEST(Journal, Crc32KnownValue) {
  // The standard CRC-32 check value of "123456789".
  EXPECT_EQ(Journal::Crc32("123456789", 9), 0xCBF43926u);
}

}  // namespace
}  // namespace hopstab::io
