// A job, parsed and validated: model + analysis + grid + options, and its identity.
//
// The job's identity is its canonical text: every resolved value (defaults included) of
// [model], [analysis] and [integrator], the grid axes as written, and [job] name, analysis and
// seed, one `section.key = value` per line, sorted. Comments, key order, includes vs inline
// values and the output path do not change it; a --set override does. The hash (FNV-1a 64)
// of that text is what a resume checks; when it differs, the differing lines are listed.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "analyses/analysis.hpp"
#include "common/params.hpp"
#include "hybrid/options.hpp"
#include "jobs/grid.hpp"
#include "jobs/ini.hpp"
#include "models/registry.hpp"

namespace hopstab::jobs {

struct JobSpec {
  std::string file;                       // job file path as given
  std::string name;                       // [job] name (default: the file's stem)
  std::string description;                // [job] description
  std::uint64_t seed = 0;                 // [job] seed
  std::uint64_t max_points = 10'000'000;  // [job] max_points: the grid-size cap
  // [job] max_result_bytes: the cap on ResultBytes (the result arrays a run holds in memory).
  std::uint64_t max_result_bytes = 4'000'000'000;
  std::uint64_t payload_doubles = 0;  // doubles per point over all fields (the journal record)
  std::uint64_t result_bytes = 0;     // the estimate CheckResultSize made (docs/JOBFILE.md)
  std::string output;                 // [job] output (default results/<name>.h5)
  // Crash-safety and progress knobs ([job] section).
  double journal_sync_seconds = 1.0;  // fsync the journal at most this often
  double snapshot_seconds = 60.0;     // rewrite the HDF5 snapshot at most this often
  std::uint64_t chunk = 64;           // points per scheduling chunk
  bool chunk_given = false;           // [job] chunk written (else the analysis may ask more)

  const models::ModelEntry* model = nullptr;
  const analyses::AnalysisEntry* analysis = nullptr;
  ParamSet model_params;     // base values (grid axes override per point)
  ParamSet analysis_params;  // base values
  hybrid::IntegratorOptions integrator;
  ParamSet integrator_params;
  Grid grid;
  IniDoc doc;

  std::string canonical;  // identity text (see above)
  std::string hash;       // 16 hex digits
};

// The [job] keys (name, analysis, output, seed, ...), for messages and the job-file reference.
const ParamTable& JobKeys();

// Parses and validates; throws ConfigError naming file, key and what is allowed.
JobSpec LoadJob(const std::string& path, const std::vector<std::string>& overrides);

// The result arrays of a job: points x (1 status byte + 8 bytes per payload double) plus 8
// bytes per grid value (axes; random and zip grids store one value per point and axis), in
// checked arithmetic. Sets job->payload_doubles and job->result_bytes; throws ConfigError
// (exit 2) naming `file`, job.max_result_bytes and the largest field when the arrays exceed
// the cap or the machine's physical memory, or a point's record does not fit the journal.
void CheckResultSize(JobSpec* job, const std::vector<analyses::FieldSpec>& fields,
                     const std::string& file);

// "1.5 GB" (decimal units), for sizes in messages.
std::string BytesText(std::uint64_t bytes);

std::string Fnv1a64Hex(const std::string& text);
// Lines of `a` not in `b` and vice versa, as "- line" / "+ line" (for the exit-4 message).
std::vector<std::string> DiffCanonical(const std::string& a, const std::string& b);

// Builds the model for one point from its parameter values (and its integrator options,
// which [integrator] grid axes change per point; default: the job's).
std::unique_ptr<models::Model> MakeModel(const JobSpec& job, const ParamSet& model_params);
std::unique_ptr<models::Model> MakeModel(const JobSpec& job, const ParamSet& model_params,
                                         const hybrid::IntegratorOptions& integrator);

}  // namespace hopstab::jobs
