#include "packages/aslip/package.hpp"

#include "packages/aslip/aslip.hpp"
#include "packages/aslip/aslip_error.hpp"
#include "packages/aslip/aslip_feasibility.hpp"

namespace hopstab::packages {

PackageEntry AslipPackage() {
  return {models::ModelEntry::For<models::AslipModel, models::AslipParams>(),
          {analyses::AslipErrorAnalysis::Entry(), analyses::AslipFeasibilityAnalysis::Entry()}};
}

}  // namespace hopstab::packages
