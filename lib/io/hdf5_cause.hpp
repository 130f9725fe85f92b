// The operating system's reason behind a failed HDF5 call, read from HDF5's error stack.
#pragma once

#include <hdf5.h>

#include <string>

namespace hopstab::io {

// The reason for the HDF5 call that has just failed (call before any other HDF5 call): the
// POSIX driver records errno's text in the error stack ("... error message = 'No space left
// on device' ..."). Empty when the failure was HDF5's own (bad metadata, a missing object).
inline std::string Hdf5SystemCause() {
  std::string cause;
  auto find = [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
    const std::string desc = e->desc ? e->desc : "";
    const std::string key = "error message = '";
    const size_t at = desc.find(key);
    if (at == std::string::npos) return 0;
    const size_t end = desc.find('\'', at + key.size());
    *static_cast<std::string*>(out) = desc.substr(at + key.size(), end - at - key.size());
    return 1;  // the first (innermost) is the cause
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, find, &cause);
  return cause;
}

}  // namespace hopstab::io
