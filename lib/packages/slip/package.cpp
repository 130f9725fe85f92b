#include "packages/slip/package.hpp"

#include "packages/slip/slip.hpp"

namespace hopstab::packages {

PackageEntry SlipPackage() {
  return {models::ModelEntry::For<models::SlipModel, models::SlipParams>(), {}};
}

}  // namespace hopstab::packages
