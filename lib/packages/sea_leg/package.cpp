#include "packages/sea_leg/package.hpp"

#include "packages/sea_leg/adaptation.hpp"
#include "packages/sea_leg/model.hpp"

namespace hopstab::packages {

PackageEntry SeaLegPackage() {
  return {models::ModelEntry::For<sea_leg::SeaLegModel, sea_leg::SeaLegModelParams>(),
          {sea_leg::AdaptationAnalysis::Entry()}};
}

}  // namespace hopstab::packages
