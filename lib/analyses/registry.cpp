#include "analyses/analysis.hpp"
#include "analyses/aslip_error.hpp"
#include "analyses/aslip_feasibility.hpp"
#include "analyses/convergence.hpp"
#include "analyses/foothold.hpp"
#include "analyses/recovery.hpp"
#include "analyses/map_analysis.hpp"
#include "analyses/stability_analysis.hpp"
#include "analyses/trajopt.hpp"
#include "analyses/response.hpp"
#include "analyses/robustness.hpp"
#include "analyses/vpp_control.hpp"

namespace hopstab::analyses {

const std::vector<AnalysisEntry>& AnalysisRegistry() {
  // One line per analysis kind.
  static const std::vector<AnalysisEntry> r = {
      MapAnalysis::Entry(),
      StabilityAnalysis::Entry(),
      ResponseAnalysis::Entry(), RobustnessAnalysis::Entry(), VppControlAnalysis::Entry(),
      TrajoptAnalysis::Entry(), TrajoptStabilityAnalysis::Entry(),
      AslipErrorAnalysis::Entry(), AslipFeasibilityAnalysis::Entry(),
      ConvergenceAnalysis::Entry(), RecoveryAnalysis::Entry(), FootholdAnalysis::Entry(),
  };
  return r;
}

const AnalysisEntry* FindAnalysis(const std::string& name) {
  for (const AnalysisEntry& e : AnalysisRegistry())
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace hopstab::analyses
