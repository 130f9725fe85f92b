#include "jobs/point_eval.hpp"

#include <algorithm>
#include <limits>
#include <mutex>
#include <ostream>

#include "common/cancel.hpp"
#include "common/errors.hpp"

namespace hopstab::jobs {
namespace {

class JobEvaluator : public PointEvaluator {
 public:
  JobEvaluator(const JobSpec& job, const analyses::Analysis& analysis,
               const io::ResultLayout& layout, std::ostream& err, const double* wall_time_max)
      : job_(job),
        analysis_(analysis),
        err_(err),
        wall_time_max_(wall_time_max ? wall_time_max : &job.integrator.wall_time_max) {
    model_params_ = job.model_params;
    analysis_params_ = job.analysis_params;
    // The layout stores run-dependent fields last; the analysis writes in its own order.
    const auto& fields = analysis.Fields();
    size_t total = 0;
    std::vector<size_t> offset;
    for (const auto& f : fields) {
      offset.push_back(total);
      total += f.size();
    }
    bool identity = true;
    size_t at = 0;
    for (const io::FieldLayout& lf : layout.fields) {
      size_t k = 0;
      while (fields[k].name != lf.name) ++k;  // LayoutFor built `layout` from these fields
      segments_.push_back({offset[k], lf.size()});
      identity &= offset[k] == at;
      at += lf.size();
    }
    if (identity) segments_.clear();
    scratch_.assign(total, 0.0);
  }

  Outcome Evaluate(std::uint64_t index, double* payload) override {
    double* out = segments_.empty() ? payload : scratch_.data();
    const cancel::PointDeadline deadline(*wall_time_max_);
    Outcome o = Run(index, out, scratch_.size());
    // A stop during the point may have cut any part of it short: not a result (the sweep
    // drops it; it stays pending). Nor is a point its deadline cut: wall_time_limit, NaN.
    if (deadline.StopSeen() || cancel::StopRequested()) return Outcome::kCancelled;
    if (deadline.Hit()) {
      // The cut may have been in the model's own build (sea_leg adapts when built): the
      // next point must not inherit a model the cap broke.
      model_.reset();
      o = Outcome::kWallTimeLimit;
      std::fill(out, out + scratch_.size(), std::numeric_limits<double>::quiet_NaN());
    }
    if (!segments_.empty())
      for (const auto& [from, n] : segments_)
        payload = std::copy_n(scratch_.data() + from, n, payload);
    return o;
  }

 private:
  Outcome Run(std::uint64_t index, double* out, size_t n) {
    key_.clear();  // reused: no allocation per point
    for (size_t a = 0; a < job_.grid.axes.size(); ++a) {
      const Axis& ax = job_.grid.axes[a];
      const double v = job_.grid.Value(index, a);
      if (ax.section == "model") {
        model_params_.Set(ax.name, v);
        key_.push_back(v);
      } else {
        analysis_params_.Set(ax.name, v);
      }
    }
    std::fill(out, out + n, std::numeric_limits<double>::quiet_NaN());
    try {
      if (!model_ || key_ != model_key_) {
        model_.reset();
        model_ = MakeModel(job_, model_params_);
        model_key_ = key_;
      }
      analyses::PointContext ctx{*model_,   analysis_params_, index,
                                 job_.seed, &model_params_,   &job_.integrator};
      return analysis_.Run(ctx, out).code;
    } catch (const ConfigError&) {
      model_.reset();
      return Outcome::kInvalidPoint;
    } catch (const std::exception& e) {
      static std::once_flag once;
      std::call_once(once, [&] {
        err_ << "hopstab: point " << index << ": internal error: " << e.what() << "\n";
      });
      return Outcome::kInternalError;
    }
  }

  const JobSpec& job_;
  const analyses::Analysis& analysis_;
  std::ostream& err_;
  const double* wall_time_max_;  // the cap per point [s]
  ParamSet model_params_, analysis_params_;
  std::vector<double> model_key_;  // model-axis values of the cached model
  std::vector<double> key_;        // model-axis values of the current point
  std::unique_ptr<models::Model> model_;
  std::vector<std::pair<size_t, size_t>> segments_;  // per layout field: (analysis offset, size)
  std::vector<double> scratch_;
};

}  // namespace

std::unique_ptr<PointEvaluator> MakeJobEvaluator(const JobSpec& job,
                                                 const analyses::Analysis& analysis,
                                                 const io::ResultLayout& layout, std::ostream& err,
                                                 const double* wall_time_max) {
  return std::make_unique<JobEvaluator>(job, analysis, layout, err, wall_time_max);
}

}  // namespace hopstab::jobs
