// The state of a sweep on disk: the HDF5 snapshot plus the journal records newer than it.
// Used by `run` (to resume), `status`, `inspect` and `merge`.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "io/result_file.hpp"
#include "jobs/job_spec.hpp"

namespace hopstab::jobs {

// Paths derived from the output path.
struct OutputPaths {
  std::string h5, journal, lock, progress;
  explicit OutputPaths(const std::string& out)
      : h5(out), journal(out + ".journal"), lock(out + ".lock"), progress(out + ".progress") {}
};

// The layout a job's result file has (shard 0/0 = whole grid).
io::ResultLayout LayoutFor(const JobSpec& job, std::uint64_t shard_index,
                           std::uint64_t shard_count);

// Empty data for a layout: status pending (or not-in-shard), fields NaN.
io::ResultData EmptyData(const io::ResultLayout& layout);
// Its status alone.
std::vector<std::int8_t> EmptyStatus(const io::ResultLayout& layout);
// n doubles, all 0.0, in memory not touched until written (with a huge-page hint).
class ZeroedArray {
 public:
  explicit ZeroedArray(std::uint64_t n);  // throws std::bad_alloc
  ~ZeroedArray();
  ZeroedArray(const ZeroedArray&) = delete;
  ZeroedArray& operator=(const ZeroedArray&) = delete;
  double* get() const { return data_; }

 private:
  std::uint64_t bytes_;
  double* data_ = nullptr;
};

// True if point `index` belongs to shard I of N (1-based; 0/0 = all points). Points are dealt
// round-robin, so shards are balanced even when cost varies smoothly along the grid.
inline bool InShard(std::uint64_t index, std::uint64_t shard_index, std::uint64_t shard_count) {
  return shard_count == 0 || index % shard_count == shard_index - 1;
}

// Applies one journal record to `data` (or to the status array and field arrays).
void ApplyRecord(const io::ResultLayout& layout, std::uint64_t index, std::int32_t status,
                 const double* payload, io::ResultData* data);
void ApplyRecord(const io::ResultLayout& layout, std::uint64_t index, std::int32_t status,
                 const double* payload, std::int8_t* status_array, double* const* fields);

// Counts per outcome code.
std::map<int, std::uint64_t> CountStatus(const std::vector<std::int8_t>& status);

// Loads layout + data from PATH (snapshot) and PATH.journal (newer records), read-only.
// Returns false if neither exists. Throws RuntimeFailure on unreadable files.
bool LoadSweep(const std::string& path, io::ResultLayout* layout, io::ResultData* data,
               io::Provenance* prov, std::uint64_t* journal_records);

}  // namespace hopstab::jobs
