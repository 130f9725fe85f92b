#include "io/journal.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/errors.hpp"
#include "io/fd_io.hpp"
#include "io/side_files.hpp"

namespace hopstab::io {
namespace {
constexpr char kMagic[8] = {'H', 'O', 'P', 'J', 'R', 'N', 'L', '1'};
constexpr char kMagicReferences[8] = {'H', 'O', 'P', 'J', 'R', 'N', 'L', '2'};
constexpr size_t kHeaderSize = 64;  // a journal of references adds its offsets and file name
constexpr size_t kReferenceSize = 16;

size_t RecordSize(const JournalHeader& h) {
  return h.references() ? kReferenceSize : 8 + 4 + 8 * size_t(h.payload) + 4;
}

std::string Errno(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

// v1: [magic | hash | payload | points | 0... | crc of bytes 0-59]. References add, after 64
// bytes, the field offsets (u64 each) and the values file's name; bytes 36-43 hold their
// counts, and the CRC covers bytes 0-59 and that tail.
std::vector<char> EncodeHeader(const JournalHeader& h) {
  std::vector<char> b(kHeaderSize, 0);
  std::memcpy(b.data(), h.references() ? kMagicReferences : kMagic, 8);
  std::memcpy(b.data() + 8, h.job_hash.data(), std::min<size_t>(16, h.job_hash.size()));
  std::memcpy(b.data() + 24, &h.payload, 4);
  std::memcpy(b.data() + 28, &h.points, 8);
  if (h.references()) {
    const std::uint32_t nf = std::uint32_t(h.field_offsets.size());
    const std::uint32_t nl = std::uint32_t(h.values_file.size());
    std::memcpy(b.data() + 36, &nf, 4);
    std::memcpy(b.data() + 40, &nl, 4);
    for (std::uint64_t o : h.field_offsets) {
      const char* c = reinterpret_cast<const char*>(&o);
      b.insert(b.end(), c, c + 8);
    }
    b.insert(b.end(), h.values_file.begin(), h.values_file.end());
  }
  std::uint32_t crc = Journal::Crc32(b.data(), 60);
  if (b.size() > kHeaderSize)
    crc = Journal::Crc32(b.data() + kHeaderSize, b.size() - kHeaderSize, crc);
  std::memcpy(b.data() + 60, &crc, 4);
  return b;
}

// Reads `n` bytes at `off`; false if the file ends first. A read the system refuses (EIO: a
// bad sector) throws: taken for a torn journal it would be truncated, or its values file
// removed as a stale temporary, losing every point it holds.
bool ReadOrThrow(int fd, const std::string& path, std::uint64_t off, void* buf, size_t n) {
  if (ReadAll(fd, off, buf, n)) return true;
  if (errno != 0) throw ReadError(Errno("cannot read journal", path));
  return false;
}

// Reads and checks the header of an open journal; returns its size in bytes, or 0 if it is not
// a whole, valid header (throws if it cannot be read).
long long ReadHeader(int fd, const std::string& path, JournalHeader* h) {
  char b[kHeaderSize];
  if (!ReadOrThrow(fd, path, 0, b, kHeaderSize)) return 0;
  const bool refs = std::memcmp(b, kMagicReferences, 8) == 0;
  if (!refs && std::memcmp(b, kMagic, 8) != 0) return 0;
  std::uint32_t crc, nf = 0, nl = 0;
  std::memcpy(&crc, b + 60, 4);
  std::vector<char> tail;
  if (refs) {
    std::memcpy(&nf, b + 36, 4);
    std::memcpy(&nl, b + 40, 4);
    if (nf == 0 || nf > kMaxReferenceFields || nl == 0 || nl > kMaxValuesFileName) return 0;
    tail.resize(8 * size_t(nf) + nl);
    if (!ReadOrThrow(fd, path, kHeaderSize, tail.data(), tail.size())) return 0;
  }
  std::uint32_t want = Journal::Crc32(b, 60);
  if (!tail.empty()) want = Journal::Crc32(tail.data(), tail.size(), want);
  if (crc != want) return 0;
  JournalHeader out;
  out.job_hash.assign(b + 8, 16);
  std::memcpy(&out.payload, b + 24, 4);
  std::memcpy(&out.points, b + 28, 8);
  if (refs) {
    out.field_offsets.resize(nf);
    std::memcpy(out.field_offsets.data(), tail.data(), 8 * size_t(nf));
    out.values_file.assign(tail.data() + 8 * size_t(nf), nl);
    // A name beside the journal, nothing else (a CRC'd header can still be anyone's).
    if (out.values_file.find('/') != std::string::npos ||
        out.values_file.find('\0') != std::string::npos || out.values_file == "." ||
        out.values_file == "..")
      return 0;
  }
  *h = std::move(out);
  return static_cast<long long>(kHeaderSize + tail.size());
}

// Replays records from an open fd; returns the offset after the last valid one (throws if a
// read fails: the records after it are not torn, only unread).
long long Replay(int fd, const std::string& path, const JournalHeader& h, long long header_size,
                 const std::function<void(const JournalRecord&)>& fn) {
  const size_t rs = RecordSize(h);
  long long off = header_size;
  // The buffer holds about 1 MiB of whole records (at least one) but never more than the
  // file: 4096 records of a large payload (aslip_fig14's foothold histories: 2 MB each) were
  // an 8 GB zero-filled buffer, 80 s of page faults in every `status`, resume and dry run of
  // such a job; and a header (CRC'd, yet anyone can write one) declaring 2^32 doubles per
  // record once asked for 2^47 bytes here.
  struct stat st;
  if (fstat(fd, &st) != 0 || st.st_size < off || std::uint64_t(st.st_size - off) < rs) return off;
  const std::uint64_t whole = std::uint64_t(st.st_size - off) / rs;
  const std::uint64_t per_mib = std::max<std::uint64_t>(1, (std::uint64_t(1) << 20) / rs);
  std::vector<char> buf(rs * size_t(std::min<std::uint64_t>(per_mib, whole)));
  std::vector<double> payload(h.references() ? 0 : h.payload);
  if (lseek(fd, off, SEEK_SET) < 0) return off;
  size_t have = 0;
  while (true) {
    ssize_t n = read(fd, buf.data() + have, buf.size() - have);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw ReadError(Errno("cannot read journal", path));
    if (n == 0) break;
    have += size_t(n);
    size_t pos = 0;
    for (; pos + rs <= have; pos += rs) {
      const char* r = buf.data() + pos;
      std::uint32_t crc;
      std::memcpy(&crc, r + rs - 4, 4);
      JournalRecord rec;
      std::memcpy(&rec.index, r, 8);
      std::memcpy(&rec.status, r + 8, 4);
      rec.crc = crc;
      if (h.references()) {
        rec.payload = nullptr;  // its CRC is checked against the values where they are
      } else {
        if (crc != Journal::Crc32(r, rs - 4)) return off;  // torn or corrupt: stop here
        std::memcpy(payload.data(), r + 12, 8 * h.payload);
        rec.payload = payload.data();
      }
      if (rec.index >= h.points) return off;
      fn(rec);
      off += rs;
    }
    std::memmove(buf.data(), buf.data() + pos, have - pos);
    have -= pos;
  }
  return off;
}
}  // namespace

// CRC-32 (IEEE 802.3, the zlib polynomial). Short inputs (a journal record: 124 bytes for a
// SLIP map) by slicing-by-8, ~4x faster than the bytewise table and twice zlib's speed at that
// size; long ones (the file seal, a result block) by zlib, 2.5x faster than slicing-by-8 there
// (120 MB: 0.056 / 0.105 s in records of 120 bytes, 0.064 / 0.026 s in blocks of 460 kB).
std::uint32_t Journal::Crc32(const void* data, size_t n, std::uint32_t crc) {
  const auto* p = static_cast<const unsigned char*>(data);
  if (n >= 1024) {
    while (n > 0) {  // zlib takes uInt lengths
      const uInt step = uInt(std::min<size_t>(n, 1u << 30));
      crc = std::uint32_t(crc32(crc, p, step));
      p += step;
      n -= step;
    }
    return crc;
  }
  static const auto table = [] {
    std::vector<std::array<std::uint32_t, 256>> t(8);
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (std::uint32_t i = 0; i < 256; ++i)
      for (int s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
    return t;
  }();
  crc = ~crc;
  while (n >= 8) {
    std::uint32_t lo, hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    lo ^= crc;
    crc = table[7][lo & 0xFF] ^ table[6][(lo >> 8) & 0xFF] ^ table[5][(lo >> 16) & 0xFF] ^
          table[4][lo >> 24] ^ table[3][hi & 0xFF] ^ table[2][(hi >> 8) & 0xFF] ^
          table[1][(hi >> 16) & 0xFF] ^ table[0][hi >> 24];
    p += 8;
    n -= 8;
  }
  for (; n; --n, ++p) crc = table[0][(crc ^ *p) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

Journal::~Journal() { Close(); }

void Journal::Open(const std::string& path, const JournalHeader& header,
                   const std::function<void(const JournalRecord&)>& on_record) {
  path_ = path;
  header_ = header;
  record_size_ = RecordSize(header);
  // Never through a planted symlink, never a device or FIFO (io/side_files.hpp).
  fd_ = OpenSideFile(path);
  struct stat st;
  fstat(fd_, &st);
  const std::vector<char> encoded = EncodeHeader(header);
  if (st.st_size < static_cast<off_t>(kHeaderSize)) {
    // New (or torn before its header was complete): write the header.
    if (ftruncate(fd_, 0) != 0 ||
        pwrite(fd_, encoded.data(), encoded.size(), 0) != ssize_t(encoded.size()) ||
        fsync(fd_) != 0)
      throw RuntimeFailure(Errno("cannot write journal header", path));
    header_size_ = end_ = static_cast<long long>(encoded.size());
  } else {
    JournalHeader h;
    header_size_ = ReadHeader(fd_, path, &h);
    if (header_size_ == 0)
      throw OutputConflict("journal " + path + " is not a hopstab journal (bad header)");
    if (h.job_hash != header.job_hash)
      throw OutputConflict("journal " + path + " belongs to another job (hash " + h.job_hash +
                           ", this job " + header.job_hash + ")");
    // The same job hash with other record sizes: another hopstab version's journal, or a
    // damaged header (its CRC matched); saying "hash X, this job X" explained nothing.
    if (h.payload != header.payload || h.points != header.points)
      throw OutputConflict("journal " + path + " of this job (hash " + h.job_hash +
                           ") holds records of " + std::to_string(h.payload) + " doubles for " +
                           std::to_string(h.points) + " points, this run " +
                           std::to_string(header.payload) + " doubles for " +
                           std::to_string(header.points) +
                           " points (written by another hopstab version?); move it away to "
                           "recompute its points, or run with --restart");
    if (h.values_file != header.values_file || h.field_offsets != header.field_offsets)
      throw OutputConflict("journal " + path + " of this job (hash " + h.job_hash + ") keeps " +
                           (h.references() ? "its values in " + h.values_file : "its values") +
                           ", this run " +
                           (header.references() ? "in " + header.values_file : "in its records") +
                           "; move it away to recompute its points, or run with --restart");
    end_ = Replay(fd_, path, h, header_size_, on_record);
    if (end_ != st.st_size && ftruncate(fd_, end_) != 0)  // drop a torn last record
      throw RuntimeFailure(Errno("cannot truncate torn journal record in", path));
  }
}

std::uint32_t Journal::ReferenceCrc(std::uint64_t index, std::int32_t status, const double* payload,
                                    std::uint32_t n) {
  char head[12];
  std::memcpy(head, &index, 8);
  std::memcpy(head + 8, &status, 4);
  return Crc32(payload, 8 * size_t(n), Crc32(head, 12));
}

void Journal::Encode(std::uint64_t index, std::int32_t status, const double* payload,
                     std::vector<char>* buf) const {
  const size_t at = buf->size();
  if (header_.references()) {
    buf->resize(at + kReferenceSize);
    char* r = buf->data() + at;
    const std::uint32_t crc = ReferenceCrc(index, status, payload, header_.payload);
    std::memcpy(r, &index, 8);
    std::memcpy(r + 8, &status, 4);
    std::memcpy(r + 12, &crc, 4);
    return;
  }
  buf->resize(at + record_size_);
  char* r = buf->data() + at;
  std::memcpy(r, &index, 8);
  std::memcpy(r + 8, &status, 4);
  std::memcpy(r + 12, payload, 8 * size_t(header_.payload));
  const std::uint32_t crc = Crc32(r, record_size_ - 4);
  std::memcpy(r + record_size_ - 4, &crc, 4);
}

void Journal::Append(const std::vector<char>& encoded) {
  if (!WriteAll(fd_, std::uint64_t(end_), encoded.data(), encoded.size())) {
    const std::string why = Errno("cannot append to journal", path_);
    // Keep the file a whole number of records.
    if (ftruncate(fd_, end_) != 0) throw RuntimeFailure(why + " (nor cut back to its last record)");
    throw RuntimeFailure(why);
  }
  end_ += static_cast<long long>(encoded.size());
  written_ += encoded.size() / record_size_;
}

void Journal::Sync() {
  if (fd_ < 0) return;
  if (fsync(fd_) != 0) throw RuntimeFailure(Errno("cannot fsync journal", path_));
  // What is on disk leaves the page cache: records are read back only by a resume or a
  // snapshot's copy, so a big run's journal (120 MB for a 1000 x 1000 map) need not sit in
  // memory. Unlinking a synced 120 MB file took 0.041 s without its pages against 0.054 s
  // with them here; a whole run showed no difference within noise (docs/PERFORMANCE.md).
  // Advice only: nothing depends on it.
  posix_fadvise(fd_, 0, 0, POSIX_FADV_DONTNEED);
}

void Journal::Truncate() {
  if (fd_ < 0) return;
  if (ftruncate(fd_, header_size_) != 0)
    throw RuntimeFailure(Errno("cannot truncate journal", path_));
  end_ = header_size_;
  Sync();
}

std::uint64_t Journal::records() const {
  return fd_ < 0 ? 0 : std::uint64_t(end_ - header_size_) / record_size_;
}

namespace {
// Copies bytes [from, to) of `src` to `dst` at `*at`, which it advances.
bool CopyRange(int src, int dst, long long from, long long to, long long* at) {
  std::vector<char> buf(1 << 20);
  while (from < to) {
    const size_t n = size_t(std::min<long long>(to - from, (long long)buf.size()));
    if (!ReadAll(src, std::uint64_t(from), buf.data(), n) ||
        !WriteAll(dst, std::uint64_t(*at), buf.data(), n))
      return false;
    from += static_cast<long long>(n);
    *at += static_cast<long long>(n);
  }
  return true;
}
}  // namespace

void Journal::DropBefore(std::uint64_t first, std::mutex& append_mu) {
  if (fd_ < 0) return;
  long long start, mid;
  {
    std::lock_guard<std::mutex> g(append_mu);
    first = std::min(first, records());
    start = header_size_ + static_cast<long long>(first * record_size_);
    mid = end_;
  }
  const std::string tmp = path_ + ".tmp";
  // Never through a planted name (the store removed a killed run's copy when it opened).
  const int out = ::open(tmp.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (out < 0) throw RuntimeFailure(Errno("cannot create", tmp));
  auto fail = [&](const std::string& what) {
    const std::string why = Errno(what, tmp);
    ::close(out);
    std::remove(tmp.c_str());
    throw RuntimeFailure(why + " (journal " + path_ + " unchanged)");
  };
  // Records appended before `mid` are complete and never rewritten: copy them unlocked.
  const std::vector<char> h = EncodeHeader(header_);
  if (!WriteAll(out, 0, h.data(), h.size())) fail("cannot write journal header to");
  long long at = static_cast<long long>(h.size());
  if (!CopyRange(fd_, out, start, mid, &at)) fail("cannot copy journal records to");
  if (fdatasync(out) != 0) fail("cannot sync");
  std::lock_guard<std::mutex> g(append_mu);
  if (!CopyRange(fd_, out, mid, end_, &at)) fail("cannot copy journal records to");
  if (std::rename(tmp.c_str(), path_.c_str()) != 0) fail("cannot rename journal");
  ::close(fd_);
  fd_ = out;
  end_ = at;  // Append writes at end_: no file position to keep
}

void Journal::Close() {
  if (fd_ >= 0) {  // no fsync: callers sync when durability matters (Sync, Truncate)
    ::close(fd_);
    fd_ = -1;
  }
}

bool ReadJournal(const std::string& path, JournalHeader* header,
                 const std::function<void(const JournalRecord&)>& on_record) {
  // Not through a symlink; O_NONBLOCK so that a FIFO planted here cannot block the open.
  int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat st;
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return false;
  }
  JournalHeader h;
  bool ok = false;
  try {
    const long long header_size = ReadHeader(fd, path, &h);
    ok = header_size > 0;
    if (ok) {
      if (header) *header = h;
      Replay(fd, path, h, header_size, on_record);
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  return ok;
}

}  // namespace hopstab::io
