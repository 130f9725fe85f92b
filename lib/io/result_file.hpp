// The HDF5 result file: layout, writer and reader (the schema is docs/SCHEMA.md).
//
// Files are written whole: to PATH.tmp, fsync'd, then renamed over PATH, so a reader (or a
// kill at any moment) only ever sees a complete file. During a run the journal holds what is
// newer than the last snapshot (io/journal.hpp).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/checked.hpp"
#include "io/file_seal.hpp"

namespace hopstab::io {

// The root attribute format_version this hopstab writes (and the newest it reads).
constexpr int kResultFormatVersion = 1;

struct AxisLayout {
  std::string name;          // dataset name under /grid
  std::string key;           // "model.theta_td"
  std::string units;         // SI unit of the stored values
  std::string written_unit;  // unit the job file used ("deg"), "" if none
  double written_factor = 1.0;
  std::string spec;  // axis text as written
  std::vector<double> values;
  std::vector<std::string> labels;  // an enumerated key's choice names (values = indices)
};

struct FieldLayout {
  std::string name, units, doc;
  std::vector<std::uint64_t> shape;                   // per point
  std::vector<std::string> dims = {};                 // names of the trailing dimensions
  std::vector<std::vector<std::string>> labels = {};  // per trailing dimension, or empty
  bool run_dependent = false;                         // stored under /timings (docs/CONTRACTS.md)
  std::uint64_t size() const {  // checked: shapes come from job and result files
    std::uint64_t n = 1;
    for (auto d : shape) n = MulOrThrow(n, d, "field size");
    return n;
  }
};

struct ResultLayout {
  // Root attributes.
  std::string job_name, analysis, model, job_hash, description;
  // /job attributes: identity and the job as read.
  std::string canonical;  // canonical job text (its hash is job_hash)
  // Written to /provenance (they vary between runs of the same job):
  std::string sources;               // every file read, concatenated with headers
  std::string overrides;             // --set arguments, one per line
  std::string grid_mode;             // cartesian | zip | random
  std::vector<std::uint64_t> shape;  // grid shape
  std::vector<AxisLayout> axes;
  std::vector<FieldLayout> fields;  // run-dependent ones last (their order in the file)
  // /options/<group> attributes (integrator, analysis, model parameter values used).
  std::map<std::string, std::map<std::string, double>> options;
  // Sharding: shard_index in 1..shard_count, or 0 / 0 for a whole-grid file.
  std::uint64_t shard_index = 0, shard_count = 0;

  std::uint64_t points() const {
    std::uint64_t n = 1;
    for (auto d : shape) n = MulOrThrow(n, d, "grid points");
    return n;
  }
  std::uint64_t payload() const {  // doubles per point over all fields
    std::uint64_t n = 0;
    for (const auto& f : fields) n = AddOrThrow(n, f.size(), "doubles per point");
    return n;
  }
};

struct ResultData {
  std::vector<std::int8_t> status;          // per point (Outcome codes)
  std::vector<std::vector<double>> fields;  // per field: points * field size, point-major
};

// Provenance: not part of the result's identity (excluded from determinism comparisons).
struct Provenance {
  std::map<std::string, std::string> text;
  std::map<std::string, double> numbers;
};

// The name of trailing dimension k of a field: its `dims[k]`, or <field>_d<k> when unnamed.
std::string TrailingDimName(const FieldLayout& f, size_t k);

// Why a layout cannot be written as one xarray dataset per group (a name used for two things,
// a dimension name with two lengths or label sets, dims / labels not matching the shape), or
// "" if it can. WriteResultFile refuses such a layout (std::logic_error).
std::string CheckLayout(const ResultLayout& layout);

// Writes a new temporary PATH.tmp.<host>.<pid>.<random> (created with O_EXCL, so never
// another writer's file nor a planted symlink's target; HDF5's POSIX driver, straight from the
// arrays), seals it (io/file_seal.hpp), fsyncs it and renames it to PATH. Throws RuntimeFailure on
// I/O errors, including too little free space for EstimateFileBytes() found before anything is
// written (PATH is then untouched).
void WriteResultFile(const std::string& path, const ResultLayout& layout, const ResultData& data,
                     const Provenance& prov);

// An upper bound on the size of the file WriteResultFile writes for these contents.
std::uint64_t EstimateFileBytes(const ResultLayout& layout, const ResultData& data,
                                const Provenance& prov);
// The same for a file with (`with_fields`) or without field data.
std::uint64_t EstimateBytes(const ResultLayout& layout, bool with_fields, const Provenance& prov);

// Throws RuntimeFailure ("not enough space", "file too large", naming PATH as unchanged) if
// the free space beside PATH or the process's file-size limit is below `need` bytes. With
// `obey_test_switch`, HOPSTAB_TEST_NO_SPACE_CHECK turns the check off.
void CheckSpaceFor(const std::string& path, std::uint64_t need, bool obey_test_switch);

// Seals the closed temporary `tmp`, fsyncs it, renames it over PATH and fsyncs the folder;
// removes `tmp` (unless `keep_on_failure`) and throws RuntimeFailure (PATH unchanged) if any
// step fails. `known`: byte ranges whose CRC the writer computed (io/file_seal.hpp).
void InstallFile(const std::string& tmp, const std::string& path,
                 const std::vector<KnownCrc>& known = {}, bool keep_on_failure = false);

// The two halves of a file written in place (io/result_image.hpp). CreateSkeleton writes the
// whole file into the existing, empty `tmp` except the field data and /provenance: every
// field dataset is contiguous, allocated and unwritten; returns each field's raw-data offset
// in the file. CompleteSkeleton, once the fields hold their values, writes
// /results/status and /provenance into it. Both throw RuntimeFailure on HDF5 errors.
std::vector<std::uint64_t> CreateSkeleton(const std::string& tmp, const ResultLayout& layout,
                                          const std::vector<std::int8_t>& status);
void CompleteSkeleton(const std::string& tmp, const ResultLayout& layout,
                      const std::vector<std::int8_t>& status, const Provenance& prov);

// True once HDF5 failed to close a file it was writing (an I/O error in its last flush): the
// library still holds it and its exit-time clean-up would crash, so the process must end
// with _Exit after flushing its own streams (apps/hopstab does).
bool Hdf5FileLeftOpen();

// Reads a result file (io/result_read.cpp). Trusts nothing in it: checks its seal, every
// HDF5 call, every object's kind and every dataset's extent against the grid before reading.
// Throws RuntimeFailure, one line naming the file, if it cannot be opened, is damaged or is
// not a hopstab file. With `with_data` false, only the layout (and provenance) are read.
// The child-process read of ReadResultFile (on by default). Only for a process that reads a
// result file while another of its threads may hold HDF5's or malloc's locks (a fork then
// inherits them held and the child never finishes: seen in tests/jobs/store_test.cpp reading
// beside the store's snapshot thread). The CLI reads before any such thread starts.
void SetChildReadGuard(bool on);

void ReadResultFile(const std::string& path, ResultLayout* layout, ResultData* data,
                    Provenance* prov, bool with_data = true);

// True if PATH exists and is an HDF5 file (cheap check). Throws ReadError when the system
// refuses the read (EIO): that says nothing about what the file is.
bool IsHdf5File(const std::string& path);

// "HDF5 1.10.8"
std::string Hdf5Version();

}  // namespace hopstab::io
