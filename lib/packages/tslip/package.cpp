#include "packages/tslip/package.hpp"

#include "packages/tslip/tslip.hpp"

namespace hopstab::packages {

PackageEntry TslipPackage() {
  // The VPP controllers and the vpp_control analysis are generic over the vpp_posture
  // capability (lib/control, lib/analyses); nothing is tslip-only beyond the model.
  return {models::ModelEntry::For<models::TslipModel, models::TslipParams>(), {}};
}

}  // namespace hopstab::packages
