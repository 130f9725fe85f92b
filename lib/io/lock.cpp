#include "io/lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

#include "common/errors.hpp"
#include "io/side_files.hpp"

namespace hopstab::io {

namespace {
// The lock of the file the output path names: a run through a symlink to OUT (or through a
// symlinked folder) must meet a run given OUT itself, so the lock sits beside the target.
std::string LockPath(const std::string& output) {
  std::error_code ec;
  const std::filesystem::path real = std::filesystem::weakly_canonical(output, ec);
  return (ec || real.empty() ? output : real.string()) + ".lock";
}
}  // namespace

OutputLock::~OutputLock() { Release(); }

void OutputLock::Acquire(const std::string& output) {
  path_ = LockPath(output);
  fd_ = OpenSideFile(path_);  // refuses a planted symlink (io/side_files.hpp)
  if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char buf[32] = {0};
    ssize_t n = pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    fd_ = -1;
    std::string pid = n > 0 ? std::string(buf, size_t(n)) : "?";
    while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
    throw OutputConflict("another hopstab run (pid " + pid + ") is writing " + output +
                         "; wait for it to finish or stop it first");
  }
  const std::string pid = std::to_string(getpid()) + "\n";
  if (ftruncate(fd_, 0) == 0) {
    ssize_t w = pwrite(fd_, pid.data(), pid.size(), 0);
    (void)w;
  }
}

void OutputLock::Release() {
  if (fd_ >= 0) {
    // The lock file is left in place: unlinking it would let a waiting process lock a
    // deleted inode while a third locks a new file.
    flock(fd_, LOCK_UN);
    ::close(fd_);
    fd_ = -1;
  }
}

bool OutputLock::IsHeld(const std::string& output) {
  const std::string p = LockPath(output);
  int fd = ::open(p.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = flock(fd, LOCK_SH | LOCK_NB) != 0;
  ::close(fd);
  return held;
}

}  // namespace hopstab::io
