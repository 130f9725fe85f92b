#include <cstdlib>
#include <iostream>
#include <new>
#include <sstream>

#include "commands.hpp"
#include "common/errors.hpp"
#include "common/version.hpp"
#include "io/result_file.hpp"

namespace hopstab::cli {

// One line per subcommand (a new command adds its line here and its functions to
// commands.hpp); `hopstab help` and the dispatch below both read this table.
const std::vector<Command>& Commands() {
  static const std::vector<Command> t = {
      {"run", "JOB.ini|DIR ... [options]",
       "run (or resume) sweeps into HDF5 files, one job after another", RunOptions, Run},
      {"validate", "JOB.ini [--set ...] [--print]",
       "parse and check a job; print the grid size (--print: the resolved job)", ValidateOptions,
       Validate},
      {"inspect", "FILE.h5|DIR ...", "job, grid axes, datasets, point counts", InspectOptions,
       Inspect},
      {"status", "FILE.h5|DIR ...", "done / failed / pending, job hash, rate and ETA",
       StatusOptions, Status},
      {"export", "FILE.h5 [--format csv|json] [-o OUT]",
       "tidy table: one row per point, grid coordinates, scalar fields, status", ExportOptions,
       Export},
      {"merge", "OUT.h5 SHARD.h5 ...", "merge shard files into the single-machine file",
       MergeOptions, Merge},
      {"list", "[ANALYSIS|MODEL|CONTROLLER [MODEL]] [--markdown]",
       "models, analyses, controllers; the keys one of them accepts", ListOptions, List},
      {"report", "DIR [-o FILE.html] [--manifest FILE.toml] [--no-figures]",
       "static HTML report of a results folder (scripts/report.py)", nullptr, Report},
  };
  return t;
}

namespace {
const Command* Find(const std::string& name) {
  for (const Command& c : Commands())
    if (name == c.name) return &c;
  return nullptr;
}
}  // namespace

std::string Usage() {
  std::ostringstream s;
  s << "usage: hopstab <command> [options]   (hopstab help COMMAND, hopstab COMMAND --help)\n"
       "\ncommands:\n";
  size_t w = 0;
  for (const Command& c : Commands()) w = std::max(w, std::string(c.name).size());
  for (const Command& c : Commands())
    s << "  " << c.name << std::string(w + 2 - std::string(c.name).size(), ' ') << c.summary
      << "\n";
  s << "\nexit codes: 0 ok, 2 bad usage or job file, 3 run-time failure, 4 output conflict,\n"
       "            130 / 143 stopped by SIGINT / SIGTERM (resumable)\n";
  return s.str();
}

std::string CommandHelp(const Command& c) {
  std::ostringstream s;
  s << "usage: hopstab " << c.name << " " << c.synopsis << "\n" << c.summary << "\n";
  if (c.describe) {
    Options o;
    c.describe(o);
    o.visible.add_options()("help,h", "print this help");
    s << "\n" << o.visible;
  }
  return s.str();
}

bool Parse(const std::string& name, const std::vector<std::string>& args, po::variables_map* vm) {
  const Command* c = Find(name);
  Options o;
  c->describe(o);
  o.visible.add_options()("help,h", "print this help");
  po::options_description all;
  all.add(o.visible).add(o.hidden);
  try {
    po::store(po::command_line_parser(args).options(all).positional(o.pos).run(), *vm);
    if (vm->count("help")) {
      std::cout << CommandHelp(*c);
      return false;
    }
    po::notify(*vm);
  } catch (const po::error& e) {
    throw ConfigError("", "",
                      std::string(e.what()) + "\nusage: hopstab " + c->name + " " + c->synopsis +
                          " (hopstab help " + c->name + ")");
  }
  return true;
}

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
  if (args.empty() || args[0] == "--help" || args[0] == "-h" ||
      (args[0] == "help" && args.size() == 1)) {
    std::cout << Usage();
    return args.empty() ? kExitUsage : kExitOk;
  }
  if (args[0] == "--version") {
    std::cout << "hopstab " << Version() << " (git " << GitRevision() << ")\n";
    return kExitOk;
  }
  if (args[0] == "help") {
    const Command* c = Find(args[1]);
    if (!c || args.size() > 2) {
      std::cerr << "hopstab: help: '" << args[1] << "' is not a command\n" << Usage();
      return kExitUsage;
    }
    std::cout << CommandHelp(*c);
    return kExitOk;
  }
  const Command* c = Find(args[0]);
  if (!c) {
    std::cerr << "hopstab: unknown command '" << args[0] << "'\n" << Usage();
    return kExitUsage;
  }
  std::vector<std::string> rest(args.begin() + 1, args.end());
  try {
    return c->run(rest);
  } catch (const ConfigError& e) {
    std::cerr << "hopstab: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const OutputConflict& e) {
    std::cerr << "hopstab: error: " << e.what() << "\n";
    return kExitOutputConflict;
  } catch (const RuntimeFailure& e) {
    std::cerr << "hopstab: error: " << e.what() << "\n";
    return kExitRuntime;
  } catch (const std::bad_alloc&) {
    // A job's size is checked before it runs (jobs::CheckResultSize); this is what is left
    // (memory taken by other processes, a result file larger than this machine's memory).
    std::cerr << "hopstab: error: out of memory (" << args[0]
              << "); free memory or make the job smaller\n";
    return kExitRuntime;
  } catch (const std::exception& e) {
    std::cerr << "hopstab: internal error: " << e.what() << "\n";
    return kExitRuntime;
  }
}

}  // namespace hopstab::cli
