// `hopstab run` and `hopstab validate`.
#include <unistd.h>

#include <boost/program_options.hpp>
#include <iostream>

#include "commands.hpp"
#include "common/errors.hpp"
#include "jobs/job_spec.hpp"
#include "jobs/runner.hpp"

namespace hopstab::cli {
namespace po = boost::program_options;

namespace {
po::variables_map ParseArgs(const std::vector<std::string>& args, po::options_description& desc,
                            const char* usage) {
  po::positional_options_description pos;
  pos.add("job", 1);
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(args).options(desc).positional(pos).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    throw ConfigError("", "", std::string(e.what()) + "\n" + usage);
  }
  if (!vm.count("job")) throw ConfigError("", "", std::string("missing JOB.ini\n") + usage);
  return vm;
}

std::string Quote(const std::string& s) {
  if (s.find_first_of(" \t'\"$") == std::string::npos) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace

int Run(const std::vector<std::string>& args) {
  const char* usage =
      "usage: hopstab run JOB.ini [--threads N] [--output FILE] [--set section.key=value ...] "
      "[--dry-run] [--quiet] [--restart] [--retry-failed] [--shard I/N]";
  po::options_description desc("run");
  desc.add_options()("job", po::value<std::string>(), "job file")
      ("threads", po::value<int>()->default_value(0), "threads (0 = all cores)")
      ("output", po::value<std::string>(), "result file")
      ("set", po::value<std::vector<std::string>>()->composing(), "override section.key=value")
      ("dry-run", "print grid size and an estimate; write nothing")
      ("quiet", "no progress line")
      ("restart", "discard previous results of this job")
      ("retry-failed", "recompute failed points")
      ("shard", po::value<std::string>(), "compute shard I of N (1-based)");
  po::variables_map vm = ParseArgs(args, desc, usage);
  // Handlers first: a signal while the job is parsed then ends the run before it writes.
  if (!vm.count("dry-run")) jobs::InstallStopHandlers();
  const std::vector<std::string> sets =
      vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  jobs::JobSpec job = jobs::LoadJob(vm["job"].as<std::string>(), sets);

  jobs::RunOptions opt;
  opt.threads = vm["threads"].as<int>();
  if (opt.threads < 0 || opt.threads > 1024)
    throw ConfigError("", "--threads", "must be in [0, 1024] (0 = all cores)");
  if (vm.count("output")) {
    opt.output = vm["output"].as<std::string>();
    if (opt.output.empty()) throw ConfigError("", "--output", "empty; give a file name");
  }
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
  if (opt.shard_count) resume += " --shard " + vm["shard"].as<std::string>();
  opt.resume_command = resume;
  return jobs::RunJob(job, opt, std::cout, std::cerr);
}

int Validate(const std::vector<std::string>& args) {
  const char* usage = "usage: hopstab validate JOB.ini [--set section.key=value ...]";
  po::options_description desc("validate");
  desc.add_options()("job", po::value<std::string>(), "job file")
      ("set", po::value<std::vector<std::string>>()->composing(), "override section.key=value");
  po::variables_map vm = ParseArgs(args, desc, usage);
  const std::vector<std::string> sets =
      vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  jobs::JobSpec job = jobs::LoadJob(vm["job"].as<std::string>(), sets);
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
