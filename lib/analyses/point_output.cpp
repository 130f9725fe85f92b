// PointOutput / FieldSpan / Analysis::Run (analyses/analysis.hpp): the checked field writes
// and the NaN-for-failed-points rule.
#include <algorithm>
#include <limits>
#include <stdexcept>

#include "analyses/analysis.hpp"

namespace hopstab::analyses {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

double& FieldSpan::operator[](size_t i) const {
  if (i >= spec_->size())
    throw std::logic_error("field " + spec_->name + ": slot " + std::to_string(i) +
                           " written, the field has " + std::to_string(spec_->size()));
  return data_[i];
}

void FieldSpan::Set(double v) const {
  if (spec_->size() != 1)
    throw std::logic_error("field " + spec_->name + " is not a scalar (" +
                           std::to_string(spec_->size()) + " slots)");
  data_[0] = v;
}

void FieldSpan::Assign(const std::vector<double>& v) const {
  std::copy_n(v.begin(), std::min(v.size(), spec_->size()), data_);
}

PointOutput::PointOutput(const std::vector<FieldSpec>& fields, double* data)
    : fields_(fields), data_(data) {
  for (const FieldSpec& f : fields_) total_ += f.size();
}

FieldSpan PointOutput::Field(size_t index) const {
  size_t offset = 0;
  for (size_t i = 0; i < index; ++i) offset += fields_.at(i).size();
  return FieldSpan(&fields_.at(index), data_ + offset);
}

FieldSpan PointOutput::operator[](const std::string& name) const {
  size_t offset = 0;
  for (const FieldSpec& f : fields_) {
    if (f.name == name) return FieldSpan(&f, data_ + offset);
    offset += f.size();
  }
  throw std::logic_error("no field " + name + " declared by this analysis");
}

void PointOutput::FillNaN() const { std::fill(data_, data_ + total_, kNaN); }

Status Analysis::Run(const PointContext& ctx, double* out) const {
  const PointOutput o(Fields(), out);
  o.FillNaN();
  Status s;
  try {
    s = Compute(ctx, o);
  } catch (...) {
    o.FillNaN();
    throw;
  }
  if (!s.ok() && !KeepsPartialResults()) o.FillNaN();
  return s;
}

}  // namespace hopstab::analyses
