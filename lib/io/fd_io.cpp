#include "io/fd_io.hpp"

#include <unistd.h>

#include <cerrno>

namespace hopstab::io {

bool ReadAll(int fd, std::uint64_t off, void* buf, size_t n) {
  char* p = static_cast<char*>(buf);
  while (n > 0) {
    const ssize_t r = pread(fd, p, n, off_t(off));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      if (r == 0) errno = 0;  // the file ended: not an error of the system's
      return false;
    }
    p += r;
    n -= size_t(r);
    off += std::uint64_t(r);
  }
  return true;
}

bool WriteAll(int fd, std::uint64_t off, const void* buf, size_t n) {
  const char* p = static_cast<const char*>(buf);
  while (n > 0) {
    const ssize_t w = pwrite(fd, p, n, off_t(off));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      if (w == 0) errno = 0;
      return false;
    }
    p += w;
    n -= size_t(w);
    off += std::uint64_t(w);
  }
  return true;
}

}  // namespace hopstab::io
