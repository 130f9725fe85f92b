#include "packages/moving_mass/package.hpp"

#include "packages/moving_mass/moving_mass.hpp"
#include "packages/moving_mass/trajopt.hpp"

namespace hopstab::packages {

PackageEntry MovingMassPackage() {
  return {models::ModelEntry::For<models::MovingMassModel, models::MovingMassParams>(),
          {analyses::TrajoptAnalysis::Entry(), analyses::TrajoptStabilityAnalysis::Entry()}};
}

}  // namespace hopstab::packages
