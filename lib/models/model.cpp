#include "models/model.hpp"

namespace hopstab::models {

const std::vector<StandardOutputInfo>& StandardOutputs() {
  static const std::vector<StandardOutputInfo> v = {
      {StandardOutput::kTdTime, {"td_time", "s", "apex to touch-down"}},
      {StandardOutput::kStanceTime, {"stance_time", "s", "touch-down to take-off"}},
      {StandardOutput::kStepTime, {"step_time", "s", "apex to apex"}},
      {StandardOutput::kStepLength, {"step_length", "m", "apex to apex horizontal travel"}},
  };
  return v;
}

double MapResult::Standard(StandardOutput o) const {
  switch (o) {
    case StandardOutput::kStepTime:
      return step_time;
    case StandardOutput::kTdTime:
      return td_time;
    case StandardOutput::kStanceTime:
      return stance_time;
    case StandardOutput::kStepLength:
      return step_length;
  }
  return kNaN;
}

void Model::DefaultInputBounds(Vec* lower, Vec* upper) const {
  const auto n = Eigen::Index(Inputs().size());
  *lower = Vec::Constant(n, -std::numeric_limits<double>::infinity());
  *upper = Vec::Constant(n, std::numeric_limits<double>::infinity());
}

const std::vector<std::pair<Capability, std::string>>& AllCapabilities() {
  static const std::vector<std::pair<Capability, std::string>> v = {
      {Capability::kApproximateStanceMap, "approximate_stance_map"},
      {Capability::kVppPosture, "vpp_posture"},
      {Capability::kFootPlacement, "foot_placement"},
  };
  return v;
}

std::vector<std::string> CapabilitySet::Names() const {
  std::vector<std::string> n;
  for (const auto& [c, name] : AllCapabilities())
    if (Has(c)) n.push_back(name);
  return n;
}

}  // namespace hopstab::models

namespace hopstab::models {
MapResult Model::MapWithJacobian(const Vec&, const Vec&, Mat*, Mat*) const {
  MapResult r;
  r.status = Status::Fail(Outcome::kInternalError,
                          "model " + Name() + " has no exact Jacobian (ask HasExactJacobian)");
  return r;
}
}  // namespace hopstab::models
