// `hopstab run` and `hopstab validate`.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iomanip>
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
  o.visible.add_options()("threads,j", po::value<int>()->default_value(0),
                          "threads (0 = all cores)")("output,o", po::value<std::string>(),
                                                     "result file (default: [job] output)")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override section.key=value (repeatable)")(
      "dry-run",
      "print the grid size and a run-time estimate from a few runs of consecutive sample points "
      "timed within a few seconds; write nothing")(
      "progress", po::value<std::string>()->default_value("auto"),
      "progress on stderr: auto (bar on a terminal, else lines), bar "
      "(one line redrawn), lines (a line every few seconds, for logs), "
      "none")("quiet,q", "no progress (--progress none)")(
      "restart", "discard previous results of this job")("retry-failed", "recompute failed points")(
      "shard", po::value<std::string>(), "compute shard I of N (1-based)");
  o.hidden.add_options()("job", po::value<std::vector<std::string>>(), "job files");
  o.pos.add("job", -1);
}

namespace {
// The job files named: each FILE as given, each DIR as its *.ini files (sorted, not recursive).
std::vector<std::string> JobFiles(const std::vector<std::string>& names) {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  for (const std::string& n : names) {
    std::error_code ec;
    if (!fs::is_directory(n, ec)) {
      out.push_back(n);
      continue;
    }
    std::vector<std::string> in_dir;
    for (const fs::directory_entry& e : fs::directory_iterator(n, ec))
      if (e.path().extension() == ".ini" && e.is_regular_file(ec))
        in_dir.push_back(e.path().string());
    if (in_dir.empty()) throw ConfigError(n, "", "a folder without .ini job files");
    std::sort(in_dir.begin(), in_dir.end());
    out.insert(out.end(), in_dir.begin(), in_dir.end());
  }
  return out;
}

std::string StateWord(int code) {
  switch (code) {
    case kExitOk:
      return "done";
    case kExitInterrupted:
      return "stopped by SIGINT (resumable)";
    case kExitTerminated:
      return "stopped by SIGTERM (resumable)";
    case kExitOutputConflict:
      return "output conflict (exit 4)";
    case kExitRuntime:
      return "run-time failure (exit 3, resumable)";
    default:
      return "exit " + std::to_string(code);
  }
}
}  // namespace

int Run(const std::vector<std::string>& args) {
  po::variables_map vm;
  if (!Parse("run", args, &vm)) return kExitOk;
  if (!vm.count("job")) throw ConfigError("", "", "missing JOB.ini (hopstab help run)");
  // Handlers first: a signal while the job is parsed then ends the run before it writes.
  if (!vm.count("dry-run")) jobs::InstallStopHandlers();
  const std::vector<std::string> sets =
      vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  const std::vector<std::string> files = JobFiles(vm["job"].as<std::vector<std::string>>());
  if (files.size() > 1 && vm.count("output"))
    throw ConfigError("", "--output",
                      "several jobs write one file each ([job] output or "
                      "results/<name>.h5); --output names one");
  // Every job is checked before any runs: a bad one is exit 2 with nothing written.
  std::vector<jobs::JobSpec> jobs_;
  for (const std::string& f : files) jobs_.push_back(jobs::LoadJob(f, sets));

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
  const std::string progress = vm["progress"].as<std::string>();
  if (progress == "auto")
    opt.progress = isatty(STDERR_FILENO) ? jobs::ProgressMode::kBar : jobs::ProgressMode::kLines;
  else if (progress == "bar")
    opt.progress = jobs::ProgressMode::kBar;
  else if (progress == "lines")
    opt.progress = jobs::ProgressMode::kLines;
  else if (progress == "none")
    opt.progress = jobs::ProgressMode::kNone;
  else
    throw ConfigError("", "--progress", "'" + progress + "'; allowed: auto, bar, lines, none");
  if (opt.quiet) opt.progress = jobs::ProgressMode::kNone;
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

  std::vector<int> codes;
  for (size_t k = 0; k < jobs_.size(); ++k) {
    // The resume command: the same job, overrides, output and shard, without --restart.
    std::string resume = "hopstab run " + Quote(files[k]);
    for (const std::string& s : sets) resume += " --set " + Quote(s);
    resume += " --output " + Quote(jobs::OutputPath(jobs_[k], opt));
    if (opt.shard_count) resume += " --shard " + Quote(vm["shard"].as<std::string>());
    if (!vm["threads"].defaulted()) resume += " --threads " + std::to_string(opt.threads);
    opt.resume_command = resume;
    codes.push_back(jobs::RunJob(jobs_[k], opt, std::cout, std::cerr));
    if (codes.back() == kExitInterrupted || codes.back() == kExitTerminated) break;
  }
  if (jobs_.size() == 1) return codes[0];
  // Several jobs: one line each, and an exit code that says whether all succeeded (a signal's
  // code when stopped by one, else the worst).
  size_t wj = 3, wo = 6;
  for (size_t k = 0; k < jobs_.size(); ++k) {
    wj = std::max(wj, jobs_[k].name.size());
    wo = std::max(wo, jobs::OutputPath(jobs_[k], opt).size());
  }
  std::cout << "\n"
            << std::left << std::setw(int(wj + 2)) << "job" << std::setw(int(wo + 2)) << "output"
            << "state\n";
  int worst = kExitOk;
  for (size_t k = 0; k < jobs_.size(); ++k) {
    std::cout << std::setw(int(wj + 2)) << jobs_[k].name << std::setw(int(wo + 2))
              << jobs::OutputPath(jobs_[k], opt)
              << (k < codes.size() ? StateWord(codes[k]) : std::string("not started")) << "\n";
    if (k < codes.size()) worst = std::max(worst, codes[k]);
  }
  const bool all_ok = worst == kExitOk && codes.size() == jobs_.size();
  std::cout << (all_ok ? "all " + std::to_string(jobs_.size()) + " jobs done\n"
                       : "not all jobs done; rerun the same command to resume\n");
  for (int c : codes)
    if (c == kExitInterrupted || c == kExitTerminated) return c;
  return worst;
}

void ValidateOptions(Options& o) {
  o.visible.add_options()("set", po::value<std::vector<std::string>>()->composing(),
                          "override section.key=value (repeatable)")(
      "print,p",
      "print the resolved job (includes and --set applied, defaults filled in) "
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
  std::cout << job.file << ": ok: job " << job.name << ", model " << job.model->name()
            << ", analysis " << job.analysis->name << ", " << job.grid.Size() << " grid points";
  if (!job.grid.axes.empty()) {
    std::cout << " (";
    for (size_t a = 0; a < job.grid.axes.size(); ++a)
      std::cout << (a ? (job.grid.mode == jobs::GridMode::kCartesian ? " x " : ", ") : "")
                << job.grid.axes[a].key << "[" << job.grid.axes[a].values.size() << "]";
    std::cout << ")";
  }
  std::cout << ", job hash " << job.hash << ", output " << job.output << "\n";
  std::cout << "result size: " << jobs::BytesText(job.result_bytes) << " (" << job.result_bytes
            << " bytes) in memory while it runs (" << job.grid.Size() << " points x "
            << job.payload_doubles
            << " doubles per point, status and grid values included; job.max_result_bytes = "
            << job.max_result_bytes << "); the file holds as much plus its metadata\n";
  return kExitOk;
}

}  // namespace hopstab::cli
