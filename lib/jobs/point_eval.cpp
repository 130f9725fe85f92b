#include "jobs/point_eval.hpp"

#include <algorithm>
#include <limits>
#include <mutex>
#include <optional>
#include <ostream>

#include "common/cancel.hpp"
#include "common/errors.hpp"

namespace hopstab::jobs {
namespace {

// The parameters of one point (grid values applied to the job's base values) and the model
// built from them, cached while the model's inputs ([model] and [integrator] axis values)
// repeat.
struct PointState {
  ParamSet model_params, analysis_params, integrator_params;
  hybrid::IntegratorOptions integrator;
  std::vector<double> key, model_key;  // model inputs of this point / of the cached model
  std::unique_ptr<models::Model> model;
};

class JobEvaluator : public PointEvaluator, public analyses::GridLine {
 public:
  JobEvaluator(const JobSpec& job, const analyses::Analysis& analysis,
               const io::ResultLayout& layout, std::ostream& err, const double* wall_time_max)
      : job_(job),
        analysis_(analysis),
        err_(err),
        wall_time_max_(wall_time_max ? wall_time_max : &job.integrator.wall_time_max) {
    for (PointState* p : {&main_, &other_}) {
      p->model_params = job.model_params;
      p->analysis_params = job.analysis_params;
      p->integrator_params = job.integrator_params;
      p->integrator = job.integrator;
    }
    for (const Axis& a : job.grid.axes) has_integrator_axis_ |= a.section == "integrator";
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
    // The grid line along the fastest axis (analyses::GridLine): a cartesian grid's last
    // axis, or a zip / random grid's whole point list.
    const auto& axes = job.grid.axes;
    line_length_ = job.grid.mode == GridMode::kCartesian ? (axes.empty() ? 1 : axes.back().Count())
                                                         : job.grid.Size();
    // The cross axis (the second-fastest) of a cartesian grid of two axes or more.
    if (job.grid.mode == GridMode::kCartesian && axes.size() >= 2) {
      cross_axis_ = axes.size() - 2;
      cross_count_ = axes[cross_axis_].Count();
    }
  }

  Outcome Evaluate(std::uint64_t index, double* payload) override {
    double* out = segments_.empty() ? payload : scratch_.data();
    const cancel::PointDeadline deadline(*wall_time_max_);
    Outcome o = Run(index, out, scratch_.size());
    // A stop during the point may have cut any part of it short: not a result (the sweep
    // drops it; it stays pending). Nor is a point its deadline cut: wall_time_limit, NaN.
    // Nor may the next point inherit anything a cut solve left: the models, and the line's
    // cache (warm starts carry the neighbour's fixed point, which must be the one the rule
    // computes, never a cut one).
    if (deadline.StopSeen() || cancel::StopRequested()) {
      ForgetCarried();
      return Outcome::kCancelled;
    }
    if (deadline.Hit()) {
      // The cut may have been in the model's own build (sea_leg adapts when built): the
      // next point must not inherit a model the cap broke.
      ForgetCarried();
      o = Outcome::kWallTimeLimit;
      std::fill(out, out + scratch_.size(), std::numeric_limits<double>::quiet_NaN());
    }
    if (!segments_.empty())
      for (const auto& [from, n] : segments_)
        payload = std::copy_n(scratch_.data() + from, n, payload);
    return o;
  }

  void ForgetCarried() {
    main_.model.reset();
    other_.model.reset();
    scratch.reset();
  }

  // analyses::GridLine
  std::uint64_t LineStart() const override { return index_ - Position(); }
  std::uint64_t Position() const override { return index_ % line_length_; }
  std::uint64_t Length() const override { return line_length_; }
  double Value(std::uint64_t k) const override {
    return job_.grid.axes.empty() ? 0.0
                                  : job_.grid.Value(LineStart() + k, job_.grid.axes.size() - 1);
  }
  Status AtIndex(std::uint64_t index, const PointFn& f) override {
    if (index == index_) return f(Context(main_, index));
    return AtPoint(index, {}, f);
  }
  Status AtValue(double v, const PointFn& f) override {
    return AtPoint(index_, Override{job_.grid.axes.size() - 1, v}, f);
  }
  bool HasCrossNeighbour() const override {
    return cross_count_ > 1 && (index_ / line_length_) % cross_count_ + 1 < cross_count_;
  }
  double CrossValue(int d) const override {
    return job_.grid.Value(index_ + std::uint64_t(d) * line_length_, cross_axis_);
  }
  Status AtCrossValue(double v, const PointFn& f) override {
    if (cross_count_ == 0) return GridLine::AtCrossValue(v, f);
    return AtPoint(index_, Override{cross_axis_, v}, f);
  }

 private:
  // One axis set to a value between its grid values (boundary location).
  struct Override {
    size_t axis;
    double value;
  };

  // Sets p's parameters to point `index`'s (one axis overridden when given) and builds its
  // model if its inputs changed. Throws ConfigError when the model refuses them.
  void Prepare(PointState& p, std::uint64_t index, std::optional<Override> set) {
    p.key.clear();  // reused: no allocation per point
    const size_t n = job_.grid.axes.size();
    for (size_t a = 0; a < n; ++a) {
      const Axis& ax = job_.grid.axes[a];
      const double v = set && set->axis == a ? set->value : job_.grid.Value(index, a);
      if (ax.section == "model") {
        p.model_params.Set(ax.name, v);
        p.key.push_back(v);
      } else if (ax.section == "integrator") {
        p.integrator_params.Set(ax.name, v);
        p.key.push_back(v);
      } else {
        p.analysis_params.Set(ax.name, v);
      }
    }
    if (!p.model || p.key != p.model_key) {
      p.model.reset();
      if (has_integrator_axis_)
        p.integrator = hybrid::IntegratorOptions::FromParams(p.integrator_params);
      p.model = MakeModel(job_, p.model_params, p.integrator);
      p.model_key = p.key;
    }
  }

  analyses::PointContext Context(PointState& p, std::uint64_t index) {
    return analyses::PointContext{*p.model,
                                  p.analysis_params,
                                  index,
                                  job_.seed,
                                  &p.model_params,
                                  &p.integrator,
                                  static_cast<analyses::GridLine*>(this)};
  }

  Status AtPoint(std::uint64_t index, std::optional<Override> set, const PointFn& f) {
    try {
      Prepare(other_, index, set);
    } catch (const ConfigError& e) {
      other_.model.reset();
      return Status::Fail(Outcome::kInvalidPoint, e.what());
    }
    return f(Context(other_, index));
  }

  Outcome Run(std::uint64_t index, double* out, size_t n) {
    index_ = index;
    std::fill(out, out + n, std::numeric_limits<double>::quiet_NaN());
    try {
      Prepare(main_, index, std::nullopt);
      return analysis_.Run(Context(main_, index), out).code;
    } catch (const ConfigError&) {
      main_.model.reset();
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
  bool has_integrator_axis_ = false;
  PointState main_;   // the point being evaluated
  PointState other_;  // its neighbours and in-between values (GridLine)
  std::uint64_t index_ = 0;
  std::uint64_t line_length_ = 1;
  size_t cross_axis_ = 0;
  std::uint64_t cross_count_ = 0;                    // 0: no cross axis
  const double* wall_time_max_;                      // the cap per point [s]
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
