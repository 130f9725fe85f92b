// The active SLIP (Piovan & Byl, sec. II-B, III) package.
#pragma once

#include "packages/package.hpp"

namespace hopstab::packages {
PackageEntry AslipPackage();
}  // namespace hopstab::packages
