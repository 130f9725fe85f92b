#include "common/version.hpp"

#include <Eigen/Core>
#include <boost/version.hpp>
#include <sstream>

namespace hopstab {
const char* Version() { return HOPSTAB_VERSION; }
const char* GitRevision() { return HOPSTAB_GIT_REV; }
std::string LibraryVersions() {
  std::ostringstream s;
  s << "Eigen " << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "." << EIGEN_MINOR_VERSION
    << ", Boost " << BOOST_VERSION / 100000 << "." << BOOST_VERSION / 100 % 1000 << "."
    << BOOST_VERSION % 100;
  return s.str();  // oneTBB and HDF5 versions are added by the layers that link them
}
}  // namespace hopstab
