#include "io/side_files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>

#include "common/errors.hpp"

namespace hopstab::io {

std::string CreateUniqueTemp(const std::string& base) {
  char host[64] = "host";
  gethostname(host, sizeof host - 1);
  host[sizeof host - 1] = '\0';
  for (char* c = host; *c; ++c)
    if (*c == '/' || *c == '.') *c = '_';
  std::random_device rd;
  std::string why;
  for (int attempt = 0; attempt < 10; ++attempt) {
    char rnd[32];
    std::snprintf(rnd, sizeof rnd, "%08x%08x", unsigned(rd()), unsigned(rd()));
    const std::string name = base + "." + host + "." + std::to_string(getpid()) + "." + rnd;
    const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd >= 0) {
      ::close(fd);
      return name;
    }
    why = std::strerror(errno);
    if (errno != EEXIST) break;
  }
  throw RuntimeFailure("cannot create a temporary " + base + ".*: " + why);
}

int OpenSideFile(const std::string& path, int extra_flags) {
  const int fd =
      ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC | extra_flags, 0644);
  if (fd < 0) {
    const int e = errno;
    if (e == ELOOP)
      throw RuntimeFailure(path + " is a symbolic link; refusing to write through it (remove it)");
    throw RuntimeFailure("cannot open " + path + ": " + std::strerror(e));
  }
  struct stat st;
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw RuntimeFailure(path + " is not a regular file; refusing to write it (remove it)");
  }
  return fd;
}

}  // namespace hopstab::io
