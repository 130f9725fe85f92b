// An exclusive advisory lock on an output (flock on PATH.lock): held while a run writes, and
// released by the kernel when the process dies, so a killed run never leaves a stale lock.
#pragma once

#include <string>

namespace hopstab::io {

class OutputLock {
 public:
  OutputLock() = default;
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  // Throws OutputConflict naming the holder's pid if another process holds it.
  void Acquire(const std::string& output);
  void Release();
  // True if some live process holds the lock on `output` (for `hopstab status`).
  static bool IsHeld(const std::string& output);

 private:
  int fd_ = -1;
  std::string path_;
};

}  // namespace hopstab::io
