// The completion journal: replay, torn-record recovery, refusal of another job's journal.
#include "io/journal.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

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

TEST(Journal, ReferencesRoundTripAndTheirCrcCoversTheValues) {
  const std::string p = TempPath("hopstab_journal_refs_");
  fs::remove(p);
  JournalHeader h{"0123456789abcdef", 2, 100};
  h.values_file = "out.h5.tmp.host.1.0123456789abcdef";
  h.field_offsets = {4096, 4896};
  const double v[2] = {1.5, -2.5};
  {
    Journal j;
    j.Open(p, h, [](const JournalRecord&) { FAIL() << "new journal has no records"; });
    std::vector<char> buf;
    j.Encode(7, 1, v, &buf);
    EXPECT_EQ(buf.size(), 16u);  // index, status, CRC: no values
    j.Append(buf);
  }
  JournalHeader read;
  std::vector<JournalRecord> seen;
  ASSERT_TRUE(ReadJournal(p, &read, [&](const JournalRecord& r) { seen.push_back(r); }));
  EXPECT_EQ(read.values_file, h.values_file);
  EXPECT_EQ(read.field_offsets, h.field_offsets);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].index, 7u);
  EXPECT_EQ(seen[0].payload, nullptr);
  EXPECT_EQ(seen[0].crc, Journal::ReferenceCrc(7, 1, v, 2));
  const double other[2] = {1.5, -2.25};
  EXPECT_NE(seen[0].crc, Journal::ReferenceCrc(7, 1, other, 2));
  EXPECT_NE(seen[0].crc, Journal::ReferenceCrc(7, 2, v, 2));
  // The same job's journal keeping its values elsewhere is refused by name.
  JournalHeader moved = h;
  moved.values_file = "out.h5.tmp.host.2.fedcba9876543210";
  Journal j;
  EXPECT_THROW(j.Open(p, moved, [](const JournalRecord&) {}), OutputConflict);
  fs::remove(p);
}

TEST(Journal, AHostileHeaderOfReferencesIsNotAJournal) {
  // A header whose CRC matches (anyone can compute one) but names a file outside the folder,
  // or claims more fields or a longer name than there are bytes: not read, no huge buffer.
  const std::string p = TempPath("hopstab_journal_bad_");
  auto write_header = [&](std::uint32_t nf, std::uint32_t nl, const std::string& tail) {
    std::vector<char> b(64, 0);
    std::memcpy(b.data(), "HOPJRNL2", 8);
    std::memcpy(b.data() + 8, "0123456789abcdef", 16);
    const std::uint32_t payload = 1;
    const std::uint64_t points = 10;
    std::memcpy(b.data() + 24, &payload, 4);
    std::memcpy(b.data() + 28, &points, 8);
    std::memcpy(b.data() + 36, &nf, 4);
    std::memcpy(b.data() + 40, &nl, 4);
    b.insert(b.end(), tail.begin(), tail.end());
    std::uint32_t crc = Journal::Crc32(b.data(), 60);
    if (b.size() > 64) crc = Journal::Crc32(b.data() + 64, b.size() - 64, crc);
    std::memcpy(b.data() + 60, &crc, 4);
    std::ofstream(p, std::ios::binary | std::ios::trunc).write(b.data(), std::streamsize(b.size()));
  };
  const std::string offset(8, '\0');
  for (const auto& [nf, nl, tail] :
       std::vector<std::tuple<std::uint32_t, std::uint32_t, std::string>>{
           {1, 5, offset + "../x5"},                 // outside the folder
           {1, 2, offset + ".."},                    // the parent itself
           {1, 3, offset + std::string("a\0b", 3)},  // a NUL in the name
           {0xFFFFFFFFu, 4, offset + "name"},        // more fields than allowed
           {1, 0xFFFFFFFFu, offset + "name"},        // a longer name than allowed
           {1, 900, offset + "short"},               // a longer name than the file holds
       }) {
    write_header(nf, nl, tail);
    JournalHeader h;
    EXPECT_FALSE(ReadJournal(p, &h, [](const JournalRecord&) {})) << tail.substr(8);
    Journal j;
    EXPECT_THROW(j.Open(p, {"0123456789abcdef", 1, 10}, [](const JournalRecord&) {}),
                 OutputConflict);
  }
  fs::remove(p);
}

TEST(Journal, Crc32KnownValue) {
  // The standard CRC-32 check value of "123456789".
  EXPECT_EQ(Journal::Crc32("123456789", 9), 0xCBF43926u);
}

}  // namespace
}  // namespace hopstab::io
