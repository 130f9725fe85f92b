// The 1-D moving-mass hopper (Ambrose & Ames) package.
#pragma once

#include "packages/package.hpp"

namespace hopstab::packages {
PackageEntry MovingMassPackage();
}  // namespace hopstab::packages
