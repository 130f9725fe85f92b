// Build identity written into every result file's provenance.
#pragma once
#include <string>

namespace hopstab {
const char* Version();      // project version, e.g. "0.1.0"
const char* GitRevision();  // short git revision at configure time, or "unknown"
// "Eigen 3.4.0, Boost 1.74.0, oneTBB ..., HDF5 ..." for the libraries compiled in.
std::string LibraryVersions();
}  // namespace hopstab
