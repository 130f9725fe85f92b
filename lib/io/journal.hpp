// The completion journal: an append-only binary file that is the source of truth for the
// points finished since the last HDF5 snapshot (docs/ARCHITECTURE.md, "Crash safety").
//
// Layout: a 64-byte header (magic "HOPJRNL1", job hash, record payload size, point count,
// header CRC), then fixed-size records [u64 index | i32 status | f64 payload[n] | u32 crc32].
// A process killed mid-write leaves at most one torn record at the end; Open() detects it by
// size or CRC and truncates it away. Records are written with write(2) as workers hand
// points over (so a SIGKILL loses only the points in flight: the kernel keeps what was
// written) and fsync'd at most every `sync_seconds` (against power loss).
//
// A journal of references ("HOPJRNL2") keeps the values elsewhere: in the file written beside
// the sweep (io/result_image.hpp), which the header names, with each field's place in it. Its
// records are [u64 index | i32 status | u32 crc32 of index, status and the n values], 16
// bytes; the values are taken from that file and a record whose CRC they do not match is not
// a result (jobs/journal_values.hpp). A 1000 x 1000 map then journals 16 MB, not 124 MB.
#pragma once

#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace hopstab::io {

struct JournalHeader {
  std::string job_hash;       // 16 hex digits
  std::uint32_t payload = 0;  // doubles per record (per point, for references)
  std::uint64_t points = 0;   // grid size
  // References: the file holding the values (a name beside the journal) and where each
  // field's values start in it (bytes). Empty: records carry their values.
  std::string values_file = {};
  std::vector<std::uint64_t> field_offsets = {};
  bool references() const { return !values_file.empty(); }
};

struct JournalRecord {
  std::uint64_t index;
  std::int32_t status;
  const double* payload;  // `payload` doubles; null for a reference
  std::uint32_t crc;      // a reference's CRC of index, status and values
};

// Limits a header of references must keep (a damaged or hostile one asks for no more).
constexpr std::uint32_t kMaxReferenceFields = 4096;
constexpr std::uint32_t kMaxReferencePayload = 4096;  // doubles per point (a writer's limit)
constexpr std::uint32_t kMaxValuesFileName = 1024;

class Journal {
 public:
  Journal() = default;
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  // Opens (creating if absent) and replays every valid record through `on_record`. Throws
  // OutputConflict if the file exists with another header, RuntimeFailure on I/O errors.
  void Open(const std::string& path, const JournalHeader& header,
            const std::function<void(const JournalRecord&)>& on_record);
  // Appends records (one write(2) call); throws RuntimeFailure (e.g. disk full) after
  // truncating a partial write away.
  void Append(const std::vector<char>& encoded);
  // Encodes one record into `buf` (for batching by the caller without holding a lock): the
  // values, or for a journal of references their CRC.
  void Encode(std::uint64_t index, std::int32_t status, const double* payload,
              std::vector<char>* buf) const;
  // A reference's CRC (what its record holds for these values).
  static std::uint32_t ReferenceCrc(std::uint64_t index, std::int32_t status, const double* payload,
                                    std::uint32_t n);
  void Sync();  // fsync
  // Empties the journal (after a snapshot holds its records).
  void Truncate();
  // Records in the file (those appended and not truncated or dropped). Under the append lock.
  std::uint64_t records() const;
  // Replaces the journal by one that holds only its records from `first` on, for a snapshot
  // that holds those before while appends go on: the records present on entry are copied to
  // PATH.tmp and fsync'd without `append_mu` (the mutex callers hold around Append), then,
  // holding it, the few appended meanwhile are copied and PATH.tmp is renamed over PATH. A
  // kill at any moment leaves the old journal (a superset) or the new one. Throws
  // RuntimeFailure (the journal is then unchanged).
  void DropBefore(std::uint64_t first, std::mutex& append_mu);
  void Close();  // closes without fsync
  std::uint64_t records_written() const { return written_; }
  size_t record_size() const { return record_size_; }

  static std::uint32_t Crc32(const void* data, size_t n, std::uint32_t crc = 0);

 private:
  int fd_ = -1;
  std::string path_;
  JournalHeader header_;
  size_t record_size_ = 0;
  std::uint64_t written_ = 0;
  long long header_size_ = 64;
  long long end_ = 0;  // file size after the last complete record
};

// Reads a journal without opening it for writing (for `hopstab status` / `inspect`).
// Returns false if there is no journal; throws on another job's journal, and ReadError when a
// read fails (EIO).
bool ReadJournal(const std::string& path, JournalHeader* header,
                 const std::function<void(const JournalRecord&)>& on_record);

}  // namespace hopstab::io
