// `hopstab validate JOB --print`: the job as hopstab resolved it (includes and --set applied,
// every default filled in), written back as a job file in the units the job used.
#pragma once

#include <string>

#include "jobs/job_spec.hpp"

namespace hopstab::cli {

// A job file that loads to the same job (same canonical text and hash): each key the job
// wrote is printed as written (with the file it came from), each default in its SI unit with
// "# default"; grid axes as written.
std::string ResolvedJobText(const jobs::JobSpec& job);

}  // namespace hopstab::cli
