// The trunk-SLIP with VPP posture control (Sharbafi et al.) package.
#pragma once

#include "packages/package.hpp"

namespace hopstab::packages {
PackageEntry TslipPackage();
}  // namespace hopstab::packages
