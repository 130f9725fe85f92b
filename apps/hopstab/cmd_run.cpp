// `hopstab run` and `hopstab validate`.
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "common/errors.hpp"
#include "jobs/job_spec.hpp"
#include "jobs/runner.hpp"
#include "resolved_job.hpp"

namespace hopstab::cli {

namespace {
// Shell-quotes unless every character is one no POSIX shell treats specially, so a printed
// command pastes as it is (linspace(10,40,300) needs quotes: '(' is shell syntax).
std::string Quote(const std::string& s) {
  const std::string safe =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./,:@%";
  if (!s.empty() && s.find_first_not_of(safe) == std::string::npos) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace

void RunOptions(Options& o) {
  o.visible.add_options()
      ("threads,j", po::value<int>()->default_value(0), "threads (0 = all cores)")
      ("output,o", po::value<std::string>(), "result file (default: [job] output)")
      ("set", po::value<std::vector<std::string>>()->composing(),
       "override section.key=value (repeatable)")
      ("dry-run", "print grid size and an estimate; write nothing")
      ("quiet,q", "no progress line")
      ("restart", "discard previous results of this job")
      ("retry-failed", "recompute failed points")
      ("shard", po::value<std::string>(), "compute shard I of N (1-based)");
  o.hidden.add_options()("job", po::value<std::string>(), "job file");
  o.pos.add("job", 1);
}

int Run(const std::vector<std::string>& args) {
  po::variables_map vm;
  if (!Parse("run", args, &vm)) return kExitOk;
  if (!vm.count("job")) throw ConfigError("", "", "missing JOB.ini (hopstab help run)");
  // Handlers first: a signal while the job is parsed then ends the run before it writes.
  if (!vm.count("dry-run")) jobs::InstallStopHandlers();
  const std::vector<std::string> sets =
      vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  jobs::JobSpec job = jobs::LoadJob(vm["job"].as<std::string>(), sets);

  jobs::RunOptions opt;
  opt.threads = vm["threads"].as<int>();
  if (opt.threads < 0 || opt.threads > 1024)
    throw ConfigError("", "--threads", "must be in [0, 1024] (0 = all cores)");
  if (vm.count("output")) opt.output = vm["output"].as<std::string>();
  opt.dry_run = vm.count("dry-run");
  opt.quiet = vm.count("quiet");
  opt.restart = vm.count("restart");
  opt.retry_failed = vm.count("retry-failed");
  opt.progress = isatty(STDOUT_FILENO) && !opt.quiet;
  if (vm.count("shard")) {
    const std::string s = vm["shard"].as<std::string>();
    unsigned long long i = 0, n = 0;
    char extra = 0;
    if (std::sscanf(s.c_str(), "%llu/%llu%c", &i, &n, &extra) != 2 || n < 1 || i < 1 || i > n)
      throw ConfigError("", "--shard", "'" + s + "' must be I/N with 1 <= I <= N");
    opt.shard_index = i;
    opt.shard_count = n;
  }
  std::string cmd = "hopstab run";
  for (const std::string& a : args) cmd += " " + Quote(a);
  opt.command_line = cmd;
  // The resume command: the same job, overrides, output and shard, without --restart.
  std::string resume = "hopstab run " + Quote(vm["job"].as<std::string>());
  for (const std::string& s : sets) resume += " --set " + Quote(s);
  resume += " --output " + Quote(jobs::OutputPath(job, opt));
  if (opt.shard_count) resume += " --shard " + Quote(vm["shard"].as<std::string>());
  if (!vm["threads"].defaulted()) resume += " --threads " + std::to_string(opt.threads);
  opt.resume_command = resume;
  return jobs::RunJob(job, opt, std::cout, std::cerr);
}

void ValidateOptions(Options& o) {
  o.visible.add_options()
      ("set", po::value<std::vector<std::string>>()->composing(),
       "override section.key=value (repeatable)")
      ("print,p", "print the resolved job (includes and --set applied, defaults filled in) "
                  "as a job file, in the units it was written in");
  o.hidden.add_options()("job", po::value<std::string>(), "job file");
  o.pos.add("job", 1);
}

int Validate(const std::vector<std::string>& args) {
  po::variables_map vm;
  if (!Parse("validate", args, &vm)) return kExitOk;
  if (!vm.count("job")) throw ConfigError("", "", "missing JOB.ini (hopstab help validate)");
  const std::vector<std::string> sets =
      vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  jobs::JobSpec job = jobs::LoadJob(vm["job"].as<std::string>(), sets);
  if (vm.count("print")) {
    std::cout << ResolvedJobText(job);
    return kExitOk;
  }
  std::cout << job.file << ": ok: job " << job.name << ", model " << job.model->name
            << ", analysis " << job.analysis->name << ", " << job.grid.Size() << " grid points";
  if (!job.grid.axes.empty()) {
    std::cout << " (";
    for (size_t a = 0; a < job.grid.axes.size(); ++a)
      std::cout << (a ? (job.grid.mode == jobs::GridMode::kCartesian ? " x " : ", ") : "")
                << job.grid.axes[a].key << "[" << job.grid.axes[a].values.size() << "]";
    std::cout << ")";
  }
  std::cout << ", job hash " << job.hash << ", output " << job.output << "\n";
  return kExitOk;
}

}  // namespace hopstab::cli
