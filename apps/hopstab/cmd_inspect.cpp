// `hopstab inspect` and `hopstab status`: what a result file holds and how far its sweep is.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>

#include "commands.hpp"
#include "common/errors.hpp"
#include "common/status.hpp"
#include "io/lock.hpp"
#include "io/side_files.hpp"
#include "jobs/run_summary.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::cli {
namespace fs = std::filesystem;

namespace {
// The files named: each FILE as given, each DIR as its *.h5 files (sorted; not recursive;
// OUT.h5.tmp snapshots in progress are not result files).
std::vector<std::string> Expand(const std::vector<std::string>& args, const char* cmd) {
  if (args.empty())
    throw ConfigError("", "", std::string("usage: hopstab ") + cmd + " FILE.h5|DIR ...");
  std::vector<std::string> out;
  for (const std::string& a : args) {
    std::error_code ec;
    if (fs::is_directory(a, ec)) {
      std::vector<std::string> in_dir;
      for (const fs::directory_entry& e : fs::directory_iterator(a, ec))
        if (e.path().extension() == ".h5" && e.is_regular_file(ec))
          in_dir.push_back(e.path().string());
      if (ec) throw ConfigError(a, "", "cannot list the folder: " + ec.message());
      if (in_dir.empty()) throw ConfigError(a, "", "a folder without .h5 files");
      std::sort(in_dir.begin(), in_dir.end());
      out.insert(out.end(), in_dir.begin(), in_dir.end());
    } else {
      out.push_back(a);
    }
  }
  return out;
}

// Runs `one` on every file; a file that fails is reported and the others still run. The
// exit code is the worst one (2 bad name, 3 unreadable file).
template <class F>
int ForEachFile(const std::vector<std::string>& files, F one) {
  int worst = kExitOk;
  for (size_t i = 0; i < files.size(); ++i) {
    if (i) std::cout << "\n";
    int code = kExitOk;
    try {
      if (!fs::exists(files[i])) throw ConfigError(files[i], "", "no such file");
      one(files[i]);
    } catch (const ConfigError& e) {
      std::cerr << "hopstab: error: " << e.what() << "\n";
      code = kExitUsage;
    } catch (const RuntimeFailure& e) {
      std::cerr << "hopstab: error: " << e.what() << "\n";
      code = kExitRuntime;
    }
    worst = std::max(worst, code);
  }
  return worst;
}

struct Counts {
  std::uint64_t ok = 0, pending = 0, failed = 0, other = 0;
};

Counts PrintCounts(const io::ResultData& data, std::ostream& out) {
  std::uint64_t ok = 0, pending = 0, failed = 0, other = 0;
  std::map<int, std::uint64_t> failures;
  for (const auto& [code, n] : jobs::CountStatus(data.status)) {
    const Outcome o = Outcome(code);
    if (o == Outcome::kOk)
      ok += n;
    else if (o == Outcome::kPending)
      pending += n;
    else if (o == Outcome::kNotInShard)
      other += n;
    else {
      failed += n;
      failures[code] += n;
    }
  }
  out << "points: " << ok << " ok, " << failed << " failed, " << pending << " pending";
  if (other) out << ", " << other << " in other shards";
  out << "\n";
  for (const auto& [code, n] : failures)
    out << "  failed " << OutcomeName(Outcome(code)) << ": " << n << " ("
        << OutcomeDescription(Outcome(code)) << ")\n";
  return {ok, pending, failed, other};
}

std::map<std::string, std::string> ReadProgress(const std::string& path) {
  std::map<std::string, std::string> kv;
  // A regular file only (a FIFO planted here would block the read), and only its start.
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(path, ec)) || fs::file_size(path, ec) > 65536)
    return kv;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    const size_t eq = line.find(" = ");
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 3);
  }
  return kv;
}

void InspectOne(const std::string& path) {
  io::ResultLayout L;
  io::ResultData D;
  io::Provenance P;
  std::uint64_t jr = 0;
  const std::string real = io::RealOutputPath(path);  // side files sit beside a link's target
  jobs::LoadSweep(real, &L, &D, &P, &jr);
  std::cout << path << ": job " << L.job_name << " (hash " << L.job_hash << "), analysis "
            << L.analysis << ", model " << L.model;
  if (L.shard_count) std::cout << ", shard " << L.shard_index << "/" << L.shard_count;
  std::cout << "\n";
  if (!L.description.empty()) std::cout << "description: " << L.description << "\n";
  std::cout << "job (canonical):\n";
  std::istringstream cj(L.canonical);
  for (std::string l; std::getline(cj, l);) std::cout << "  " << l << "\n";
  std::cout << "grid (" << L.grid_mode << ", " << L.points() << " points, shape [";
  for (size_t i = 0; i < L.shape.size(); ++i) std::cout << (i ? ", " : "") << L.shape[i];
  std::cout << "]):\n";
  for (const io::AxisLayout& a : L.axes) {
    std::cout << "  /grid/" << a.name << " [" << a.values.size() << "] " << a.units << "  " << a.key
              << " = " << a.spec;
    if (!a.labels.empty()) std::cout << "  (labels; values are choice indices)";
    std::cout << "\n";
  }
  std::cout << "datasets:\n  /results/status "
            << "[grid] int8 outcome codes\n";
  for (const io::FieldLayout& f : L.fields) {
    std::cout << (f.run_dependent ? "  /timings/" : "  /results/") << f.name << " [grid";
    for (size_t k = 0; k < f.shape.size(); ++k)
      std::cout << ", " << io::TrailingDimName(f, k) << " " << f.shape[k];
    std::cout << "] " << f.units << "  " << f.doc << "\n";
  }
  PrintCounts(D, std::cout);
  if (jr)
    std::cout << "(" << jr << " points from the journal " << real
              << ".journal not yet in the snapshot)\n";
  if (P.text.count("state"))
    std::cout << "state: " << P.text["state"] << ", updated " << P.text["updated_utc"] << "\n";
}

struct StatusRow {
  std::string file, job, state;
  Counts counts;
};

StatusRow StatusOne(const std::string& path) {
  io::ResultLayout L;
  io::ResultData D;
  io::Provenance P;
  std::uint64_t jr = 0;
  const std::string real = io::RealOutputPath(path);  // side files sit beside a link's target
  jobs::LoadSweep(real, &L, &D, &P, &jr);
  std::cout << path << ": job " << L.job_name << ", hash " << L.job_hash;
  if (L.shard_count) std::cout << ", shard " << L.shard_index << "/" << L.shard_count;
  std::cout << "\n";
  const Counts counts = PrintCounts(D, std::cout);
  std::uint64_t pending = 0;
  for (auto s : D.status) pending += Outcome(s) == Outcome::kPending;
  const bool running = io::OutputLock::IsHeld(path);
  auto prog = ReadProgress(real + ".progress");
  std::string state = running ? "running" : (pending == 0 ? "complete" : "stopped (resumable)");
  std::cout << "state: " << state;
  // The progress file is advisory (and anyone may have written it): a value that is not a
  // number is ignored, not an error.
  char* end = nullptr;
  const std::string rate_text =
      prog.count("rate_points_per_second") ? prog["rate_points_per_second"] : "";
  const double rate = std::strtod(rate_text.c_str(), &end);
  if (!rate_text.empty() && end && *end == '\0' && std::isfinite(rate)) {
    std::cout << "; last rate " << rate << " points/s (" << prog["threads"] << " threads, "
              << prog["updated_utc"] << ")";
    if (pending && rate > 0)
      std::cout << "; ETA " << jobs::FormatDuration(double(pending) / rate) << " at that rate";
  }
  std::cout << "\n";
  return {path, L.job_name, state, counts};
}
}  // namespace

void InspectOptions(Options& o) {
  o.hidden.add_options()("files", po::value<std::vector<std::string>>(), "files");
  o.pos.add("files", -1);
}

int Inspect(const std::vector<std::string>& args) {
  po::variables_map vm;
  if (!Parse("inspect", args, &vm)) return kExitOk;
  const auto files = Expand(
      vm.count("files") ? vm["files"].as<std::vector<std::string>>() : std::vector<std::string>{},
      "inspect");
  return ForEachFile(files, InspectOne);
}

void StatusOptions(Options& o) {
  o.hidden.add_options()("files", po::value<std::vector<std::string>>(), "files");
  o.pos.add("files", -1);
}

int Status(const std::vector<std::string>& args) {
  po::variables_map vm;
  if (!Parse("status", args, &vm)) return kExitOk;
  const auto files = Expand(
      vm.count("files") ? vm["files"].as<std::vector<std::string>>() : std::vector<std::string>{},
      "status");
  std::vector<StatusRow> rows;
  const int code = ForEachFile(files, [&](const std::string& p) { rows.push_back(StatusOne(p)); });
  if (files.size() > 1) {
    // One line per file that could be read, aligned, for a folder of many jobs.
    size_t wf = 4, wj = 3;
    for (const StatusRow& r : rows)
      wf = std::max(wf, r.file.size()), wj = std::max(wj, r.job.size());
    std::cout << "\n"
              << std::left << std::setw(int(wf + 2)) << "file" << std::setw(int(wj + 2)) << "job"
              << std::right << std::setw(10) << "ok" << std::setw(10) << "failed" << std::setw(10)
              << "pending"
              << "  state\n";
    for (const StatusRow& r : rows)
      std::cout << std::left << std::setw(int(wf + 2)) << r.file << std::setw(int(wj + 2)) << r.job
                << std::right << std::setw(10) << r.counts.ok << std::setw(10) << r.counts.failed
                << std::setw(10) << r.counts.pending << "  " << r.state << "\n";
    if (rows.size() < files.size())
      std::cout << (files.size() - rows.size()) << " of " << files.size()
                << " files could not be read (see the errors above)\n";
  }
  return code;
}

}  // namespace hopstab::cli
