// The passive SLIP package (Piovan & Byl, sec. II-A).
#pragma once

#include "packages/package.hpp"

namespace hopstab::packages {
PackageEntry SlipPackage();
}  // namespace hopstab::packages
