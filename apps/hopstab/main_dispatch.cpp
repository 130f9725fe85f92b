#include <cstdlib>
#include <iostream>
#include <map>

#include "commands.hpp"
#include "common/errors.hpp"
#include "common/version.hpp"
#include "io/result_file.hpp"

namespace hopstab::cli {
namespace {
const char* kUsage =
    "usage: hopstab <command> [options]\n"
    "\n"
    "commands:\n"
    "  run JOB.ini [--threads N] [--output FILE] [--set section.key=value ...]\n"
    "              [--dry-run] [--quiet] [--restart] [--retry-failed] [--shard I/N]\n"
    "                              run (or resume) a sweep into an HDF5 file\n"
    "  validate JOB.ini [--set ...] parse and check a job; print the grid size\n"
    "  inspect FILE.h5              job, grid axes, datasets, point counts\n"
    "  status FILE.h5               done / failed / pending, job hash, rate and ETA\n"
    "  merge OUT.h5 SHARD.h5 ...    merge shard files into the single-machine file\n"
    "  list                         models (with parameters) and analyses\n"
    "  report DIR [-o FILE.html]    static HTML report of a results folder (scripts/report.py)\n"
    "\n"
    "exit codes: 0 ok, 2 bad usage or job file, 3 run-time failure, 4 output conflict,\n"
    "            130 / 143 stopped by SIGINT / SIGTERM (resumable)\n";
}  // namespace

int Dispatch(const std::vector<std::string>& args);

int Main(int argc, char** argv) {
  const int code = Dispatch(std::vector<std::string>(argv + 1, argv + argc));
  // HDF5's exit-time clean-up crashes on a file it failed to close (a write error in its
  // last flush): end the process without it, after our own output is out.
  if (io::Hdf5FileLeftOpen()) {
    std::cout.flush();
    std::cerr.flush();
    std::_Exit(code);
  }
  return code;
}

int Dispatch(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return args.empty() ? kExitUsage : kExitOk;
  }
  if (args[0] == "--version") {
    std::cout << "hopstab " << Version() << " (git " << GitRevision() << ")\n";
    return kExitOk;
  }
  const std::map<std::string, int (*)(const std::vector<std::string>&)> commands = {
      {"run", Run},       {"validate", Validate}, {"inspect", Inspect}, {"list", List},
      {"status", Status}, {"merge", Merge},       {"report", Report},
  };
  auto it = commands.find(args[0]);
  if (it == commands.end()) {
    std::cerr << "hopstab: unknown command '" << args[0] << "'\n" << kUsage;
    return kExitUsage;
  }
  std::vector<std::string> rest(args.begin() + 1, args.end());
  try {
    return it->second(rest);
  } catch (const ConfigError& e) {
    std::cerr << "hopstab: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const OutputConflict& e) {
    std::cerr << "hopstab: error: " << e.what() << "\n";
    return kExitOutputConflict;
  } catch (const RuntimeFailure& e) {
    std::cerr << "hopstab: error: " << e.what() << "\n";
    return kExitRuntime;
  } catch (const std::exception& e) {
    std::cerr << "hopstab: internal error: " << e.what() << "\n";
    return kExitRuntime;
  }
}

}  // namespace hopstab::cli
