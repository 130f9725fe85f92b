#include "io/side_files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "common/errors.hpp"
#include "io/fd_io.hpp"

namespace hopstab::io {

std::string CreateUniqueTemp(const std::string& base) {
  char host[64] = "host";
  gethostname(host, sizeof host - 1);
  host[sizeof host - 1] = '\0';
  for (char* c = host; *c; ++c)
    if (*c == '/' || *c == '.') *c = '_';
  std::random_device rd;
  std::string why;
  int err = 0;
  for (int attempt = 0; attempt < 10; ++attempt) {
    char rnd[32];
    std::snprintf(rnd, sizeof rnd, "%08x%08x", unsigned(rd()), unsigned(rd()));
    const std::string name = base + "." + host + "." + std::to_string(getpid()) + "." + rnd;
    const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd >= 0) {
      ::close(fd);
      return name;
    }
    err = errno;
    why = std::strerror(err);
    if (err != EEXIST) break;
  }
  throw CreateError("cannot create a temporary " + base + ".*: " + why +
                        (IsNoSpace(err) ? " (disk full or quota exceeded)" : ""),
                    err);
}

void WriteWholeFile(const std::string& path, const std::string& bytes) {
  const std::string tmp = CreateUniqueTemp(path + ".tmp");
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_NOFOLLOW | O_CLOEXEC);
  const bool ok = fd >= 0 && WriteAll(fd, 0, bytes.data(), bytes.size()) && ::fsync(fd) == 0;
  const int err = errno;
  if (fd >= 0) ::close(fd);
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = ok ? errno : err;
    std::remove(tmp.c_str());
    throw RuntimeFailure("cannot write " + path + ": " + (e ? std::strerror(e) : "short write") +
                         (IsNoSpace(e) ? " (disk full or quota exceeded)" : ""));
  }
}

void SyncFolderOf(const std::string& path) {
  const std::string dir = std::filesystem::absolute(path).parent_path().string();
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  const bool ok = fd >= 0 && ::fsync(fd) == 0;
  const int err = errno;
  if (fd >= 0) ::close(fd);
  if (!ok) throw RuntimeFailure("cannot sync the folder " + dir + ": " + std::strerror(err));
}

int RemoveStaleTemps(const std::string& base) {
  namespace fs = std::filesystem;
  const fs::path b(base);
  const fs::path dir = b.has_parent_path() ? b.parent_path() : fs::path(".");
  const std::string prefix = b.filename().string() + ".";
  auto is_hex16 = [](const std::string& t) {
    return t.size() == 16 && t.find_first_not_of("0123456789abcdef") == std::string::npos;
  };
  int removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    // <host>.<pid>.<hex16>: the host has no '.' (CreateUniqueTemp replaces them).
    const std::string rest = name.substr(prefix.size());
    const size_t d1 = rest.find('.'), d2 = d1 == std::string::npos ? d1 : rest.find('.', d1 + 1);
    if (d1 == 0 || d1 == std::string::npos || d2 == std::string::npos) continue;
    const std::string pid = rest.substr(d1 + 1, d2 - d1 - 1), rnd = rest.substr(d2 + 1);
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos || !is_hex16(rnd))
      continue;
    struct stat st;
    const std::string path = (dir / name).string();
    if (::lstat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_uid != ::geteuid())
      continue;
    if (::unlink(path.c_str()) == 0) ++removed;
  }
  return removed;
}

int OpenSideFile(const std::string& path, int extra_flags) {
  const int fd =
      ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC | extra_flags, 0644);
  if (fd < 0) {
    const int e = errno;
    if (e == ELOOP)
      throw RuntimeFailure(path + " is a symbolic link; refusing to write through it (remove it)");
    throw CreateError("cannot open " + path + ": " + std::strerror(e), e);
  }
  struct stat st;
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw RuntimeFailure(path + " is not a regular file; refusing to write it (remove it)");
  }
  return fd;
}

std::string RealOutputPath(const std::string& output) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path p = output;
  // Link by link (the target may not exist yet: a dangling link names the file to create);
  // a loop is left to the open that follows, which fails with ELOOP and names the file.
  for (int hops = 0; hops < 40 && fs::is_symlink(fs::symlink_status(p, ec)); ++hops) {
    const fs::path t = fs::read_symlink(p, ec);
    if (ec || t.empty()) return output;
    p = t.is_absolute() ? t : p.parent_path() / t;
  }
  return p.lexically_normal().string();
}

}  // namespace hopstab::io
