// One grid point of a job: its parameter values from the grid, its model (cached per worker
// while the model-axis values repeat), the analysis' Run, and the payload in the result
// layout's field order.
#pragma once

#include <iosfwd>
#include <memory>

#include "analyses/analysis.hpp"
#include "io/result_file.hpp"
#include "jobs/job_spec.hpp"
#include "jobs/sweep.hpp"

namespace hopstab::jobs {

// An evaluator for one worker thread. `analysis` and `layout` (LayoutFor(job)) must outlive
// it; the first internal error of the run is reported on `err`.
std::unique_ptr<PointEvaluator> MakeJobEvaluator(const JobSpec& job,
                                                 const analyses::Analysis& analysis,
                                                 const io::ResultLayout& layout, std::ostream& err);

}  // namespace hopstab::jobs
