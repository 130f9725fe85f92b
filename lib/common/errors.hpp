// User-facing errors and the CLI's exit codes.
//
// Exceptions are for bad input and broken contracts only (STYLE.md rule 6); numerical failures
// return a Status. Only the scheduler and main() catch.
#pragma once

#include <stdexcept>
#include <string>

namespace hopstab {

// Exit codes of the hopstab CLI (docs/ARCHITECTURE.md).
enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 2,           // bad command line, bad job file or config
  kExitRuntime = 3,         // failure while running (I/O error, disk full, ...)
  kExitOutputConflict = 4,  // output holds a different job, or another run holds the lock
  kExitInterrupted = 130,   // SIGINT
  kExitTerminated = 143,    // SIGTERM
};

// A problem with a job file, a config or a command-line value. what() is one line naming the
// file, the key and what is allowed.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& key, const std::string& problem)
      : std::runtime_error(Format(file, key, problem)), file_(file), key_(key) {}
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  static std::string Format(const std::string& file, const std::string& key,
                            const std::string& problem) {
    std::string s = file.empty() ? std::string("<command line>") : file;
    if (!key.empty()) s += ": " + key;
    return s + ": " + problem;
  }
  std::string file_, key_;
};

// The output file cannot be used: it holds another job, or another run is writing it.
class OutputConflict : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A run-time failure (I/O, disk full): finished work is preserved, the run can be resumed.
class RuntimeFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A read the system refused (EIO: a bad sector, a lost network file system) while reading a
// file: not evidence that the file is damaged or foreign, so never a reason to refuse it as
// such (exit 4) or to overwrite it; exit 3 like any I/O failure.
class ReadError : public RuntimeFailure {
 public:
  using RuntimeFailure::RuntimeFailure;
};

}  // namespace hopstab
