#include "analyses/analysis.hpp"
#include "analyses/convergence.hpp"
#include "analyses/foothold.hpp"
#include "analyses/map_analysis.hpp"
#include "analyses/recovery.hpp"
#include "analyses/response.hpp"
#include "analyses/robustness.hpp"
#include "analyses/stability_analysis.hpp"
#include "analyses/vpp_control.hpp"

namespace hopstab::analyses {

const std::vector<AnalysisEntry>& GenericAnalyses() {
  // One line per generic analysis; analyses that exist for one model are in its package.
  static const std::vector<AnalysisEntry> r = {
      MapAnalysis::Entry(),        StabilityAnalysis::Entry(),  ResponseAnalysis::Entry(),
      RobustnessAnalysis::Entry(), VppControlAnalysis::Entry(), ConvergenceAnalysis::Entry(),
      RecoveryAnalysis::Entry(),   FootholdAnalysis::Entry(),
  };
  return r;
}

}  // namespace hopstab::analyses
