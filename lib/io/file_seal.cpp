#include "io/file_seal.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "common/errors.hpp"
#include "io/fd_io.hpp"
#include "io/journal.hpp"

namespace hopstab::io {
namespace {

// The seal is text, so `head -c 512 FILE` shows it:
//   "hopstab-seal 1\nbytes <file size>\ncrc32 <8 hex digits>\n", NUL-padded to kSealBytes.
// The CRC covers the whole file, the seal included with its 8 digits read as '0's, so a
// damaged seal is found as surely as damaged data.
constexpr char kMagic[] = "hopstab-seal 1\n";
constexpr unsigned char kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

std::string Errno(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

std::string Header(std::uint64_t bytes, std::uint32_t crc) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%08x", crc);
  return std::string(kMagic) + "bytes " + std::to_string(bytes) + "\ncrc32 " + digits + "\n";
}

// CRC of the file's bytes [kSealBytes, size) after the seal block `block` (with its digits
// zeroed by the caller). The ranges in `known` (sorted, disjoint, past the seal block) are not
// read: their CRCs are combined in (CRC-32 of a concatenation from its parts' CRCs).
std::uint32_t FileCrc(int fd, const std::string& path, const char* block, std::uint64_t size,
                      const std::vector<KnownCrc>& known = {}) {
  std::uint32_t crc = Journal::Crc32(block, kSealBytes);
  std::vector<char> buf(1 << 20);
  auto read_crc = [&](std::uint64_t off, std::uint64_t end) {
    while (off < end) {
      const size_t n = size_t(std::min<std::uint64_t>(buf.size(), end - off));
      if (!ReadAll(fd, off, buf.data(), n)) {
        if (errno != 0) throw ReadError(Errno("cannot read", path));
        throw RuntimeFailure("cannot read " + path + ": it ended early (shortened meanwhile?)");
      }
      crc = Journal::Crc32(buf.data(), n, crc);
      off += n;
    }
  };
  std::uint64_t off = kSealBytes;
  for (const KnownCrc& k : known) {
    if (k.offset < off || k.offset + k.length > size)
      throw std::logic_error("seal of " + path + ": known CRC ranges overlap or run past the end");
    read_crc(off, k.offset);
    crc = std::uint32_t(crc32_combine(crc, k.crc, z_off_t(k.length)));
    off = k.offset + k.length;
  }
  read_crc(off, size);
  return crc;
}

// Offset of the 8 CRC digits in a seal block, or npos if the block is not a well-formed seal.
size_t DigitsAt(const char* block, std::uint64_t* bytes) {
  const std::string s(block, strnlen(block, kSealBytes));
  if (s.compare(0, sizeof kMagic - 1, kMagic) != 0) return std::string::npos;
  size_t p = sizeof kMagic - 1;
  if (s.compare(p, 6, "bytes ") != 0) return std::string::npos;
  p += 6;
  std::uint64_t v = 0;
  size_t nd = 0;
  for (; p < s.size() && s[p] >= '0' && s[p] <= '9' && nd < 20; ++p, ++nd)
    v = v * 10 + (s[p] - '0');
  if (nd == 0 || nd >= 20 || s.compare(p, 7, "\ncrc32 ") != 0) return std::string::npos;
  p += 7;
  if (p + 9 > s.size() || s[p + 8] != '\n') return std::string::npos;
  // Lower-case digits only, as written: 'A' would read as 'a', and a flip of the bit that
  // tells them apart would go unnoticed.
  for (size_t i = 0; i < 8; ++i)
    if (!((s[p + i] >= '0' && s[p + i] <= '9') || (s[p + i] >= 'a' && s[p + i] <= 'f')))
      return std::string::npos;
  *bytes = v;
  return p;
}

}  // namespace

void SealFile(const std::string& path, const std::vector<KnownCrc>& known) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) throw RuntimeFailure(Errno("cannot open", path) + " to seal it");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st;
  if (fstat(fd, &st) != 0) throw RuntimeFailure(Errno("cannot stat", path));
  const std::uint64_t size = std::uint64_t(st.st_size);
  char block[kSealBytes] = {0};
  const std::string zero = Header(size, 0);  // digits "00000000", as VerifySeal reads them
  std::memcpy(block, zero.data(), zero.size());
  const std::string sealed = Header(size, FileCrc(fd, path, block, size, known));
  std::memset(block, 0, sizeof block);
  std::memcpy(block, sealed.data(), sealed.size());
  if (pwrite(fd, block, kSealBytes, 0) != ssize_t(kSealBytes))
    throw RuntimeFailure(Errno("cannot write the seal of", path));
}

SealState VerifySeal(int fd, const std::string& path) {
  struct stat st;
  if (fstat(fd, &st) != 0) throw RuntimeFailure(Errno("cannot stat", path));
  const std::uint64_t size = std::uint64_t(st.st_size);
  char block[kSealBytes] = {0};
  if (size < 8 || !ReadAll(fd, 0, block, size_t(std::min<std::uint64_t>(size, kSealBytes)))) {
    if (size >= 8 && errno != 0) throw ReadError(Errno("cannot read", path));
    throw RuntimeFailure(path + " is not a hopstab result file (too short to be HDF5: " +
                         std::to_string(size) + " bytes)");
  }
  // A file written before seals existed has HDF5's superblock at offset 0.
  if (std::memcmp(block, kHdf5Signature, 8) == 0) return SealState::kUnsealed;
  std::uint64_t declared = 0;
  const size_t at = DigitsAt(block, &declared);
  if (at == std::string::npos) {
    unsigned char sig[8] = {0};
    const bool read = size >= kSealBytes + 8 && ReadAll(fd, kSealBytes, sig, 8);
    if (!read && size >= kSealBytes + 8 && errno != 0) throw ReadError(Errno("cannot read", path));
    const bool hdf5_after = read && std::memcmp(sig, kHdf5Signature, 8) == 0;
    throw RuntimeFailure(hdf5_after ? path + " is damaged: its seal (the first " +
                                          std::to_string(kSealBytes) + " bytes) is unreadable"
                                    : path + " is not a hopstab result file (no HDF5 signature)");
  }
  if (declared != size)
    throw RuntimeFailure(path + " is damaged: " + std::to_string(size) + " bytes, its seal says " +
                         std::to_string(declared) + " (truncated or extended)");
  const std::uint32_t want =
      std::uint32_t(std::strtoul(std::string(block + at, 8).c_str(), nullptr, 16));
  for (size_t i = 0; i < 8; ++i) block[at + i] = '0';
  const std::uint32_t got = FileCrc(fd, path, block, size);
  if (got != want) {
    char m[64];
    std::snprintf(m, sizeof m, "crc32 %08x, sealed as %08x", got, want);
    throw RuntimeFailure(path + " is damaged: its contents do not match its seal (" + m +
                         "; changed after hopstab wrote it)");
  }
  return SealState::kSealed;
}

}  // namespace hopstab::io
