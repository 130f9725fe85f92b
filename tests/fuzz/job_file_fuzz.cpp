// libFuzzer harness for the job-file parser: the INI reader (jobs::ReadIni, includes and
// duplicates), then every [grid] value through the axis parser (jobs::ParseAxis), as
// `hopstab validate` would meet them. A ConfigError is the expected refusal; a crash, a
// sanitizer report, a hang past -timeout, an out-of-memory past -rss_limit_mb or any other
// exception is a finding. How to build and run: docs/RELIABILITY.md, "Fuzzing".
#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <string>

#include "common/errors.hpp"
#include "jobs/grid.hpp"
#include "jobs/ini.hpp"

namespace {
const std::uint64_t kMaxPoints = 10'000'000;  // JobSpec::max_points' default

std::string InputPath() {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir && *dir ? dir : "/tmp") + "/hopstab-fuzz-job." + std::to_string(getpid()) +
         ".ini";
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  static const std::string path = InputPath();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) std::abort();
  if (size && ::write(fd, data, size) != ssize_t(size)) std::abort();
  ::close(fd);
  try {
    hopstab::jobs::IniDoc doc = hopstab::jobs::ReadIni(path);
    for (const hopstab::jobs::IniEntry* e : doc.Section("grid")) {
      if (e->key == "mode") {
        hopstab::jobs::ParseGridMode(e->file, e->value);
        continue;
      }
      try {
        // As LoadJob does: counted under the default max_points, materialised after (an
        // unbounded parse of linspace(a, b, 1e9) is 8 GB, an out-of-memory, not a finding).
        hopstab::jobs::Axis a = hopstab::jobs::ParseAxis(
            e->file, e->key, e->value, hopstab::jobs::GridMode::kCartesian, kMaxPoints, false);
        a.Materialise();
      } catch (const hopstab::ConfigError&) {
      }
    }
  } catch (const hopstab::ConfigError&) {
  }
  return 0;
}
