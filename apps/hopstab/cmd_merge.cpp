// `hopstab merge OUT.h5 SHARD...`: shards of one job -> the file one machine would write.
#include <filesystem>
#include <iostream>
#include <map>
#include <set>

#include "commands.hpp"
#include "common/errors.hpp"
#include "common/status.hpp"
#include "common/version.hpp"
#include "io/lock.hpp"
#include "io/result_file.hpp"
#include "io/side_files.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::cli {
namespace fs = std::filesystem;

void MergeOptions(Options& o) {
  o.hidden.add_options()("files", po::value<std::vector<std::string>>(), "OUT.h5 SHARD.h5 ...");
  o.pos.add("files", -1);
}

int Merge(const std::vector<std::string>& argv) {
  po::variables_map vm;
  if (!Parse("merge", argv, &vm)) return kExitOk;
  const std::vector<std::string> args =
      vm.count("files") ? vm["files"].as<std::vector<std::string>>() : std::vector<std::string>{};
  if (args.size() < 2) throw ConfigError("", "", "usage: hopstab merge OUT.h5 SHARD.h5 ...");
  const std::string out = args[0];
  if (out.empty()) throw ConfigError("", "OUT.h5", "empty output path");
  // The output's lock, as `run` takes it: of two merges into one output (the "last array task
  // merges" pattern) or a merge and a run, one writes and the other exits 4. The existence
  // check is made under the lock, so the loser cannot overwrite the winner's file.
  io::OutputLock lock;
  try {
    lock.Acquire(out);
  } catch (const RuntimeFailure& e) {
    throw OutputConflict("cannot lock " + out + " (" + e.what() + ")");
  }
  // A killed merge's temporary (with the lock held, no live writer owns one).
  io::RemoveStaleTemps(out + ".tmp");
  std::error_code ec;
  if (fs::exists(fs::symlink_status(out, ec)))
    throw OutputConflict(out + " exists; refusing to overwrite it (remove it first)");
  io::ResultLayout merged;
  io::ResultData data;
  std::map<std::uint64_t, std::string> seen_shards;
  std::vector<std::string> problems;
  std::uint64_t count = 0;
  for (size_t k = 1; k < args.size(); ++k) {
    const std::string& p = args[k];
    if (!fs::exists(p)) throw ConfigError(p, "", "no such shard file");
    io::ResultLayout L;
    io::ResultData D;
    jobs::LoadSweep(p, &L, &D, nullptr, nullptr);
    if (L.shard_count == 0) throw ConfigError(p, "", "not a shard file (written without --shard)");
    if (k == 1) {
      merged = L;
      count = L.shard_count;
      data = jobs::EmptyData(L);  // all pending (shard 1/N marks others not-in-shard: reset below)
      std::fill(data.status.begin(), data.status.end(), std::int8_t(Outcome::kPending));
    } else if (L.job_hash != merged.job_hash) {
      throw OutputConflict(p + " belongs to another job (hash " + L.job_hash + ", first shard " +
                           merged.job_hash + ")");
    } else if (L.shard_count != count) {
      throw OutputConflict(p + " is shard " + std::to_string(L.shard_index) + "/" +
                           std::to_string(L.shard_count) + ", the first is of " +
                           std::to_string(count));
    }
    if (seen_shards.count(L.shard_index)) {
      problems.push_back("overlap: shard " + std::to_string(L.shard_index) + " given twice (" +
                         seen_shards[L.shard_index] + ", " + p + ")");
      continue;
    }
    seen_shards[L.shard_index] = p;
    std::uint64_t pending = 0;
    for (std::uint64_t i = 0; i < L.points(); ++i) {
      if (!jobs::InShard(i, L.shard_index, L.shard_count)) continue;
      if (Outcome(D.status[i]) == Outcome::kPending) {
        ++pending;
        continue;
      }
      data.status[i] = D.status[i];
      for (size_t f = 0; f < L.fields.size(); ++f) {
        const std::uint64_t sz = L.fields[f].size();
        std::copy(D.fields[f].begin() + std::ptrdiff_t(i * sz),
                  D.fields[f].begin() + std::ptrdiff_t((i + 1) * sz),
                  data.fields[f].begin() + std::ptrdiff_t(i * sz));
      }
    }
    if (pending)
      problems.push_back("gap: shard " + std::to_string(L.shard_index) + " (" + p + ") has " +
                         std::to_string(pending) + " pending points");
  }
  for (std::uint64_t s = 1; s <= count; ++s)
    if (!seen_shards.count(s))
      problems.push_back("gap: shard " + std::to_string(s) + "/" + std::to_string(count) +
                         " missing");
  if (!problems.empty()) {
    std::cerr << "hopstab: merge refused; nothing written:\n";
    for (const std::string& p : problems) std::cerr << "  " << p << "\n";
    return kExitOutputConflict;
  }
  merged.shard_index = merged.shard_count = 0;
  io::Provenance prov;
  prov.text["merged_from"] = "";
  for (const auto& [i, p] : seen_shards) prov.text["merged_from"] += p + "\n";
  prov.text["hopstab_version"] = Version();
  prov.text["git_revision"] = GitRevision();
  prov.text["state"] = "complete";
  io::WriteResultFile(out, merged, data, prov);
  std::cout << "merged " << seen_shards.size() << " shards of job " << merged.job_name << " ("
            << merged.points() << " points) -> " << out << "\n";
  return kExitOk;
}

}  // namespace hopstab::cli
