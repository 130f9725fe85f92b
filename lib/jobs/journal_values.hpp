// The values of a journal of references (io/journal.hpp): its records hold each point's index,
// status and the CRC of its values, which are in the file written beside the sweep
// (io/result_image.hpp) that the journal's header names. They are read from there, slab by
// slab, and a record counts only where the values match its CRC: a file cut short, damaged,
// replaced or gone leaves its points to be computed again, never wrong.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "io/journal.hpp"
#include "io/result_file.hpp"

namespace hopstab::jobs {

struct JournalReference {
  std::uint64_t index;
  std::int32_t status;
  std::uint32_t crc;
};

// The file a journal of references names beside `journal_path`, opened for reading (not
// through a symlink, never a FIFO or device); fd() is -1 where there is none. Open it when
// the journal is read: a run renames it into place when it ends, and the open file is
// still the one the records were read with.
class ValuesFile {
 public:
  ValuesFile(const std::string& journal_path, const io::JournalHeader& header);
  ~ValuesFile();
  ValuesFile(const ValuesFile&) = delete;
  ValuesFile& operator=(const ValuesFile&) = delete;
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

// Calls `apply` (index, status, the payload in the layout's order) for each of `records` whose
// values, read from `file`, match its CRC; points in increasing order, a point's records in
// journal order. Returns how many matched. Never throws for a missing or damaged file (its
// records simply do not match); throws ReadError when a read of it fails (EIO).
std::uint64_t ResolveReferences(
    const ValuesFile& file, const io::JournalHeader& header, const io::ResultLayout& layout,
    std::vector<JournalReference> records,
    const std::function<void(std::uint64_t, std::int32_t, const double*)>& apply);

}  // namespace hopstab::jobs
