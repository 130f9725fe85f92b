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
// it; the first internal error of the run is reported on `err`. Each point runs under the
// wall-clock cap *wall_time_max, read per point (null: the job's integrator.wall_time_max;
// the dry run passes its budget). A point that saw a stop request is kCancelled (not a
// result); one the cap cut is kWallTimeLimit with its fields NaN.
std::unique_ptr<PointEvaluator> MakeJobEvaluator(const JobSpec& job,
                                                 const analyses::Analysis& analysis,
                                                 const io::ResultLayout& layout, std::ostream& err,
                                                 const double* wall_time_max = nullptr);

}  // namespace hopstab::jobs
