// libFuzzer harness for the result-file reader (io::ReadResultFile, lib/io/result_read.cpp).
//
// Each input is written to a file and read as `inspect` reads it. Inputs that are sealed
// exercise the seal check (any change must be refused there); inputs that start with HDF5's
// signature at offset 0 are "unsealed" files, as hopstab wrote them before seals, and go
// straight to the hardened HDF5 reader, which is what this harness mostly explores. The only
// acceptable outcomes are a successful read or a RuntimeFailure; anything else (a crash, a
// sanitizer report, a hang past -timeout, another exception) is a finding. How to build and
// run: docs/RELIABILITY.md, "Fuzzing".
#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/errors.hpp"
#include "io/result_file.hpp"

namespace {
std::string InputPath() {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir && *dir ? dir : "/tmp") + "/hopstab-fuzz-result." +
         std::to_string(getpid()) + ".h5";
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  static const std::string path = InputPath();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) std::abort();
  for (size_t off = 0; off < size;) {
    const ssize_t n = ::write(fd, data + off, size - off);
    if (n <= 0) std::abort();
    off += size_t(n);
  }
  ::close(fd);
  hopstab::io::ResultLayout layout;
  hopstab::io::ResultData results;
  hopstab::io::Provenance prov;
  try {
    hopstab::io::ReadResultFile(path, &layout, &results, &prov, true);
    // What was read must be self-consistent: the arrays have the sizes the layout says.
    if (results.status.size() != layout.points() || results.fields.size() != layout.fields.size())
      std::abort();
    for (size_t k = 0; k < layout.fields.size(); ++k)
      if (results.fields[k].size() != layout.points() * layout.fields[k].size()) std::abort();
  } catch (const hopstab::RuntimeFailure&) {
    // refused: fine
  }
  return 0;
}
