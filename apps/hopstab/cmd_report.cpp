// `hopstab report DIR [-o FILE] [--manifest FILE] [--no-figures]`: the static HTML report of a
// results folder. The page and its figures are drawn by scripts/report.py (matplotlib); this
// command finds the script and Debian's python3 and runs it with the arguments as given.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "common/errors.hpp"

namespace hopstab::cli {
namespace fs = std::filesystem;
namespace {

// scripts/report.py: $HOPSTAB_SCRIPTS_DIR, else next to an ancestor of the executable
// (build/apps/hopstab -> <repo>/scripts; <prefix>/bin -> <prefix>/share/hopstab/scripts), else
// the working directory's scripts/ (running from the repository).
fs::path FindScript(std::string* searched) {
  std::vector<fs::path> candidates;
  if (const char* d = std::getenv("HOPSTAB_SCRIPTS_DIR")) candidates.push_back(fs::path(d));
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (fs::path p = exe.parent_path(); !p.empty(); p = p.parent_path()) {
      candidates.push_back(p / "scripts");
      candidates.push_back(p / "share" / "hopstab" / "scripts");
      if (p == p.root_path()) break;
    }
  }
  candidates.push_back(fs::current_path(ec) / "scripts");
  for (const fs::path& c : candidates)
    if (fs::is_regular_file(c / "report.py", ec)) return c / "report.py";
  *searched = "$HOPSTAB_SCRIPTS_DIR, scripts/ and share/hopstab/scripts/ in the folders above " +
              exe.string() + ", and " + candidates.back().string();
  return {};
}

}  // namespace

int Report(const std::vector<std::string>& args) {
  if (args.empty())  // --help goes to report.py, which prints the whole usage
    throw ConfigError("", "",
                      "usage: hopstab report DIR [-o FILE.html] [--manifest FILE.toml] "
                      "[--no-figures]");
  std::string searched;
  const fs::path script = FindScript(&searched);
  if (script.empty())
    throw ConfigError("", "",
                      "report: scripts/report.py not found (looked in " + searched +
                          "); set HOPSTAB_SCRIPTS_DIR to the scripts folder");
  const char* py_env = std::getenv("HOPSTAB_PYTHON");
  // Debian's python3 has h5py, numpy and matplotlib (scripts/setup.sh); a pyenv shim may not.
  const std::string python = py_env ? py_env : "/usr/bin/python3";
  std::vector<std::string> argv_s = {python, script.string()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::cout.flush();
  const pid_t pid = fork();
  if (pid < 0) throw RuntimeFailure("report: cannot start " + python);
  if (pid == 0) {
    execv(python.c_str(), argv.data());
    std::cerr << "hopstab: error: report: cannot run " << python << " (set HOPSTAB_PYTHON)\n";
    _exit(kExitRuntime);
  }
  int st = 0;
  while (waitpid(pid, &st, 0) < 0) {
    if (errno != EINTR) throw RuntimeFailure("report: lost the report.py process");
  }
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  return 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

}  // namespace hopstab::cli
