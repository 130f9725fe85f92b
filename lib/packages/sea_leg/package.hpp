// The articulated series-elastic leg (Hutter, Remy & Siegwart) package.
#pragma once

#include "packages/package.hpp"

namespace hopstab::packages {
PackageEntry SeaLegPackage();
}  // namespace hopstab::packages
