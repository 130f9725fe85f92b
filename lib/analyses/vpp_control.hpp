// `vpp_control` (Sharbafi et al., sec. II-D-2): event-based control of the VPP angle on the
// TSLIP. Per point: the map linearised at the nominal fixed point S* = [y_design, 90 deg, 0, 0]
// in the state and in gamma (eqs. 3-8), controllability, the dead-beat and DLQR (eqs. 11-12)
// gains and their closed-loop eigenvalues; then, for the perturbed apex state given by the
// state keys, the eq. 13 estimate y_f, the map linearised at S_f* = [y_f, 90 deg, 0, 0], and
// the closed-loop eigenvalues at S_f* without the estimate (A_f - B_f K_0: the nominal gain
// applied at the final height) and with it (A_f - B_f K_f).
//
// The VPP controllers in the loop of the closed-loop analyses are registry entries
// (control/vpp_entries.hpp); this analysis shares their design keys (control::VppDesignKeys).
#pragma once

#include <memory>

#include "analyses/analysis.hpp"
#include "control/vpp_gains.hpp"

namespace hopstab::analyses {

class VppControlAnalysis : public Analysis {
 public:
  VppControlAnalysis(const control::VppDesign& d, double y_design);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  control::VppDesign d_;
  double y_design_;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
