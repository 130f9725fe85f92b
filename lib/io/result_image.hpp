// The final result file of a run, written while the sweep runs (issue 17, docs/ARCHITECTURE.md
// "Crash safety").
//
// A 1000 x 1000 map holds 113 MB of fields. Written whole after the last point, the run ended
// with 0.4-0.6 s of copying, checksumming and syncing after the workers had finished
// (docs/PERFORMANCE.md). Here the temporary that becomes the file is created at the start with
// HDF5's whole structure, its field datasets allocated (blocks reserved: the writes beside the
// sweep cannot meet a full disk) and left unwritten. As each block of points is finished the
// store's thread writes its values into place, notes their CRC-32 for the seal and, every
// journal sync, has the disk take them (fdatasync). Committing is then writing the blocks not
// yet written, the status and /provenance, sealing (reading only what is not field data),
// syncing and renaming. The journal and the interval snapshots are unchanged: a run killed at
// any moment leaves a stale temporary, which the next run of the output removes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/file_seal.hpp"
#include "io/result_file.hpp"

namespace hopstab::io {

class ResultImage {
 public:
  // Points per block (fields of a map: 4096 points x 14 doubles = 460 kB per block).
  static constexpr std::uint64_t kBlockPoints = 4096;
  // Doubles copied, NaN-patched and written at a time (1 MB).
  static constexpr std::uint64_t kStageDoubles = std::uint64_t(1) << 17;

  ResultImage() = default;
  ~ResultImage();  // removes a temporary that was not committed
  ResultImage(const ResultImage&) = delete;
  ResultImage& operator=(const ResultImage&) = delete;

  // Creates PATH.tmp.<unique> for `layout` with `status` as the points' initial outcomes.
  // Returns false, leaving nothing behind, where that cannot be done (too little free space
  // for a second copy of the file beside a snapshot, a file-size limit, a file system that
  // cannot reserve it; `why` says which): the caller then writes the file whole at the end.
  bool Create(const std::string& path, const ResultLayout& layout,
              const std::vector<std::int8_t>& status, std::string* why);
  bool active() const { return fd_ >= 0; }
  std::uint64_t blocks() const { return blocks_; }

  // Writes block b's points of every field from `fields` into the file, NaN for the points
  // whose `status` says they hold no values (pending, not in shard), and notes its CRCs.
  // fields[k] holds field k's values point-major from point `base` on (0: whole arrays;
  // the block's first point: a block's own buffer); a null fields[k], or a null `fields`,
  // writes NaN. Writing a block again replaces it. One thread at a time; throws
  // RuntimeFailure on I/O errors.
  void WriteBlock(std::uint64_t b, const double* const* fields, const std::int8_t* status,
                  std::uint64_t base = 0) {
    PlaceBlock(b, fields, status, base, true);
  }
  bool written(std::uint64_t b) const { return written_[b] != 0; }
  // Notes block b's CRCs as WriteBlock would, without writing: its values are already in
  // place (written by WritePoints).
  void NoteBlock(std::uint64_t b, const double* const* fields, const std::int8_t* status,
                 std::uint64_t base);
  // Writes field k's values of points [first, first + count) (point-major) into place.
  // Thread-safe (pwrite); throws RuntimeFailure.
  void WritePoints(size_t k, std::uint64_t first, std::uint64_t count, const double* values);
  // The temporary's name (beside PATH) and each field's offset in it.
  std::string name() const;
  const std::vector<std::uint64_t>& offsets() const { return offsets_; }
  // Reads block b's values of field k back (a written block: what WriteBlock wrote) into
  // `to` (the block's points * size doubles). Throws RuntimeFailure.
  void ReadBlock(std::uint64_t b, size_t k, double* to) const;
  // fdatasync: the disk takes what is written so far while the sweep goes on (a big file's
  // sync at the end was 0.1 s here). Throws RuntimeFailure.
  void Sync();

  // Writes the blocks not yet written (from whole arrays `fields`, as WriteBlock with base 0),
  // the status and the provenance; seals, fsyncs and renames the file over PATH. Throws
  // RuntimeFailure (PATH unchanged, temporary removed).
  void Commit(const double* const* fields, const std::vector<std::int8_t>& status,
              const Provenance& prov);

  // Removes the temporary; inactive afterwards.
  void Abandon() { Discard(); }
  // Leaves the temporary where it is (a journal of references points into it); inactive
  // afterwards. With keep_on_failure, a failed Commit leaves it too.
  void Keep();
  void set_keep_on_failure(bool keep) { keep_on_failure_ = keep; }

 private:
  void Discard();
  void PlaceBlock(std::uint64_t b, const double* const* fields, const std::int8_t* status,
                  std::uint64_t base, bool write);

  std::string path_, tmp_;
  ResultLayout layout_;
  int fd_ = -1;
  bool keep_on_failure_ = false;
  std::uint64_t blocks_ = 0;
  std::vector<std::uint64_t> offsets_;           // per field: raw data in the file
  std::vector<std::vector<std::uint32_t>> crc_;  // per field, per block
  std::vector<char> written_;                    // per block
  std::vector<char> dropped_;                    // per block: its pages left the cache (Sync)
  std::vector<double> stage_;                    // part of one field's block, NaN-patched
};

}  // namespace hopstab::io
