#include "jobs/journal_values.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "common/errors.hpp"
#include "io/fd_io.hpp"

namespace hopstab::jobs {

ValuesFile::ValuesFile(const std::string& journal_path, const io::JournalHeader& header) {
  if (!header.references()) return;
  path_ = (std::filesystem::path(journal_path).parent_path() / header.values_file).string();
  // O_NONBLOCK: a FIFO planted there cannot block the open.
  fd_ = ::open(path_.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  struct stat st;
  if (fd_ >= 0 && (fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode))) {
    ::close(fd_);
    fd_ = -1;
  }
}

ValuesFile::~ValuesFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::uint64_t ResolveReferences(
    const ValuesFile& file, const io::JournalHeader& header, const io::ResultLayout& layout,
    std::vector<JournalReference> records,
    const std::function<void(std::uint64_t, std::int32_t, const double*)>& apply) {
  const size_t nf = layout.fields.size();
  const int fd = file.fd();
  if (fd < 0 || records.empty() || !header.references() || header.field_offsets.size() != nf ||
      header.payload != layout.payload() || header.points != layout.points())
    return 0;
  struct stat st;
  if (fstat(fd, &st) != 0) return 0;
  const std::uint64_t size = std::uint64_t(st.st_size);
  std::vector<std::uint64_t> n(nf);
  for (size_t k = 0; k < nf; ++k) n[k] = layout.fields[k].size();
  std::stable_sort(
      records.begin(), records.end(),
      [](const JournalReference& a, const JournalReference& b) { return a.index < b.index; });
  // Slabs of about 8 MB: each field's values of the slab in one read (slabs of 1024 points
  // made a 1000 x 1000 map's resolve 13,000 reads).
  const std::uint64_t kSlab = std::max<std::uint64_t>(
      1, (std::uint64_t(8) << 20) / (sizeof(double) * std::max<std::uint64_t>(1, header.payload)));
  std::vector<std::vector<double>> slab(nf);
  std::vector<std::uint64_t> have(nf);  // points of the slab the file holds, per field
  std::vector<double> payload(header.payload);
  std::uint64_t matched = 0;
  for (size_t r = 0; r < records.size();) {
    if (records[r].index >= layout.points()) {
      ++r;
      continue;
    }
    const std::uint64_t first = records[r].index / kSlab * kSlab;
    const std::uint64_t count = std::min(layout.points(), first + kSlab) - first;
    for (size_t k = 0; k < nf; ++k) {
      slab[k].resize(count * n[k]);
      const std::uint64_t point_bytes = n[k] * sizeof(double);
      const std::uint64_t base = header.field_offsets[k];
      // A file cut short (a crash before its blocks reached the disk) still gives what it has.
      std::uint64_t avail = 0;
      if (point_bytes == 0)
        avail = count;
      else if (base <= size && first <= (size - base) / point_bytes)
        avail = std::min(count, (size - base) / point_bytes - first);
      if (avail && point_bytes &&
          !io::ReadAll(fd, base + first * point_bytes, slab[k].data(), avail * point_bytes)) {
        // A read the system refuses (EIO) stops the run: taken for missing values, the
        // points would be dropped from the journal that replaces this one.
        if (errno != 0)
          throw ReadError("cannot read the journal's values in " + file.path() + ": " +
                          std::strerror(errno));
        avail = 0;
      }
      have[k] = avail;
    }
    for (; r < records.size() && records[r].index < first + count; ++r) {
      const JournalReference& rec = records[r];
      const std::uint64_t j = rec.index - first;
      bool ok = true;
      double* p = payload.data();
      for (size_t k = 0; k < nf && ok; ++k) {
        ok = j < have[k];
        if (ok) p = std::copy_n(slab[k].data() + j * n[k], n[k], p);
      }
      if (!ok || io::Journal::ReferenceCrc(rec.index, rec.status, payload.data(), header.payload) !=
                     rec.crc)
        continue;
      apply(rec.index, rec.status, payload.data());
      ++matched;
    }
  }
  return matched;
}

}  // namespace hopstab::jobs
