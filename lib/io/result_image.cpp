#include "io/result_image.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>

#include "common/errors.hpp"
#include "common/status.hpp"
#include "io/fd_io.hpp"
#include "io/journal.hpp"
#include "io/side_files.hpp"

namespace hopstab::io {

namespace {
// After a failed WriteAll: errno, or 0 when the file took nothing.
RuntimeFailure WriteError(const std::string& path) {
  return RuntimeFailure("cannot write " + path + ": " +
                        (errno ? std::strerror(errno) : "nothing written"));
}
}  // namespace

ResultImage::~ResultImage() { Discard(); }

void ResultImage::Keep() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  tmp_.clear();
}

void ResultImage::Discard() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!tmp_.empty()) std::remove(tmp_.c_str());
  tmp_.clear();
}

bool ResultImage::Create(const std::string& path, const ResultLayout& layout,
                         const std::vector<std::int8_t>& status, std::string* why) {
  Discard();
  path_ = path;
  layout_ = layout;
  try {
    // Room for all of it beside the snapshot, the test switch ignored: the fallback (the file
    // written whole at the end) is what a tight disk gets, and how that fails is tested.
    CheckSpaceFor(path, EstimateBytes(layout, true, {}), false);
    tmp_ = CreateUniqueTemp(path + ".tmp");
    offsets_ = CreateSkeleton(tmp_, layout, status);
    fd_ = ::open(tmp_.c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC);
    if (fd_ < 0) throw RuntimeFailure(std::string("cannot open the skeleton: ") + strerror(errno));
    struct stat st;
    if (fstat(fd_, &st) != 0) throw RuntimeFailure(std::string("cannot stat: ") + strerror(errno));
    // Blocks reserved now: the writes beside the sweep cannot meet a full disk.
    if (const int err = posix_fallocate(fd_, 0, st.st_size))
      throw RuntimeFailure(std::string("cannot reserve its blocks: ") + strerror(err));
    blocks_ = (layout.points() + kBlockPoints - 1) / kBlockPoints;
    crc_.assign(layout.fields.size(), std::vector<std::uint32_t>(blocks_, 0));
    written_.assign(blocks_, 0);
    dropped_.assign(blocks_, 0);
    return true;
  } catch (const std::exception& e) {
    if (why) *why = e.what();
    Discard();
    return false;
  }
}

void ResultImage::NoteBlock(std::uint64_t b, const double* const* fields, const std::int8_t* status,
                            std::uint64_t base) {
  PlaceBlock(b, fields, status, base, false);
}

void ResultImage::WritePoints(size_t k, std::uint64_t first, std::uint64_t count,
                              const double* values) {
  const std::uint64_t n = layout_.fields[k].size();
  if (!WriteAll(fd_, offsets_[k] + first * n * 8, values, size_t(count * n * sizeof(double))))
    throw WriteError(tmp_);
}

std::string ResultImage::name() const {
  const size_t slash = tmp_.find_last_of('/');
  return slash == std::string::npos ? tmp_ : tmp_.substr(slash + 1);
}

void ResultImage::PlaceBlock(std::uint64_t b, const double* const* fields,
                             const std::int8_t* status, std::uint64_t base, bool write) {
  const std::uint64_t first = b * kBlockPoints;
  const std::uint64_t last = std::min(layout_.points(), first + kBlockPoints);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t k = 0; k < layout_.fields.size(); ++k) {
    const std::uint64_t n = layout_.fields[k].size();
    const double* values = fields ? fields[k] : nullptr;
    // Through a bounded buffer: a block of a field with large points (a foothold history of
    // 2 MB per point) is gigabytes. Doubles [from, to) of the field, point-major.
    std::uint32_t crc = 0;
    for (std::uint64_t from = first * n; from < last * n; from += kStageDoubles) {
      const std::uint64_t to = std::min(last * n, from + kStageDoubles);
      if (!write && values) {  // nothing to patch: the CRC of the values as they are
        bool patch = false;
        for (std::uint64_t i = from / n; i * n < to && !patch; ++i)
          patch = NeverComputed(Outcome(status[i]));
        if (!patch) {
          crc = Journal::Crc32(values + (from - base * n), (to - from) * sizeof(double), crc);
          continue;
        }
      }
      if (values)
        stage_.assign(values + (from - base * n), values + (to - base * n));
      else
        stage_.assign(to - from, nan);
      for (std::uint64_t i = from / n; i * n < to; ++i)
        if (NeverComputed(Outcome(status[i])))
          std::fill(stage_.begin() + std::ptrdiff_t(std::max(i * n, from) - from),
                    stage_.begin() + std::ptrdiff_t(std::min((i + 1) * n, to) - from), nan);
      const size_t bytes = stage_.size() * sizeof(double);
      crc = Journal::Crc32(stage_.data(), bytes, crc);
      if (!write) continue;
      if (!WriteAll(fd_, offsets_[k] + from * 8, stage_.data(), bytes)) throw WriteError(tmp_);
    }
    crc_[k][b] = crc;
  }
  written_[b] = 1;
}

void ResultImage::ReadBlock(std::uint64_t b, size_t k, double* to) const {
  const std::uint64_t first = b * kBlockPoints;
  const std::uint64_t last = std::min(layout_.points(), first + kBlockPoints);
  const std::uint64_t n = layout_.fields[k].size();
  errno = 0;
  if (!ReadAll(fd_, offsets_[k] + first * n * 8, to, size_t((last - first) * n * sizeof(double))))
    throw RuntimeFailure("cannot read back " + tmp_ + ": " +
                         (errno ? std::strerror(errno) : "end of file"));
}

void ResultImage::Sync() {
  if (fd_ < 0) return;
  if (fdatasync(fd_) != 0)
    throw RuntimeFailure("cannot sync " + tmp_ + ": " + std::strerror(errno));
  // What is on disk of the finished blocks leaves the page cache (nothing reads it back but a
  // snapshot: the seal takes the blocks' CRCs), so a big file holds about a second of blocks
  // in memory, not all of them. Only finished blocks: the kernel keeps the pages a range only
  // touches, and a page still being filled, once dropped, had to be read back from disk by
  // the next write into it (workers writing a journal of references' values stalled on that:
  // 2-thread 1000 x 1000 map 17 % over the maps alone without the drop, 20 % with it
  // dropping the whole file). Advice only.
  for (std::uint64_t b = 0; b < blocks_;) {
    if (!written_[b] || dropped_[b]) {
      ++b;
      continue;
    }
    std::uint64_t e = b;
    while (e < blocks_ && written_[e] && !dropped_[e]) dropped_[e++] = 1;
    const std::uint64_t first = b * kBlockPoints;
    const std::uint64_t last = std::min(layout_.points(), e * kBlockPoints);
    for (size_t k = 0; k < layout_.fields.size(); ++k) {
      const std::uint64_t n = layout_.fields[k].size();
      posix_fadvise(fd_, off_t(offsets_[k] + first * n * 8), off_t((last - first) * n * 8),
                    POSIX_FADV_DONTNEED);
    }
    b = e;
  }
}

void ResultImage::Commit(const double* const* fields, const std::vector<std::int8_t>& status,
                         const Provenance& prov) {
  std::vector<KnownCrc> known;
  try {
    for (std::uint64_t b = 0; b < blocks_; ++b)
      if (!written_[b]) WriteBlock(b, fields, status.data());
    ::close(fd_);
    fd_ = -1;
    CompleteSkeleton(tmp_, layout_, status, prov);
    // Each field's CRC from its blocks' (zlib's crc32_combine), in file order for the seal.
    for (size_t k = 0; k < layout_.fields.size(); ++k) {
      const std::uint64_t n = layout_.fields[k].size();
      KnownCrc c{offsets_[k], layout_.points() * n * 8, 0};
      if (c.length == 0) continue;
      c.crc = crc_[k][0];
      for (std::uint64_t b = 1; b < blocks_; ++b) {
        const std::uint64_t pts =
            std::min(layout_.points(), (b + 1) * kBlockPoints) - b * kBlockPoints;
        c.crc = std::uint32_t(crc32_combine(c.crc, crc_[k][b], z_off_t(pts * n * 8)));
      }
      known.push_back(c);
    }
    std::sort(known.begin(), known.end(),
              [](const KnownCrc& a, const KnownCrc& b) { return a.offset < b.offset; });
  } catch (const RuntimeFailure& e) {
    const std::string tmp = tmp_;
    if (keep_on_failure_)
      Keep();
    else
      Discard();
    throw RuntimeFailure(std::string(e.what()) + " while writing " + tmp + "; " + path_ +
                         " is unchanged");
  }
  const std::string tmp = tmp_;
  tmp_.clear();  // InstallFile removes it on failure (unless kept)
  InstallFile(tmp, path_, known, keep_on_failure_);
}

}  // namespace hopstab::io
