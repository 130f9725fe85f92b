// Numbers as text for what the CLI prints back to a user: the shortest decimal that reads
// back to the same double (0.1, not 0.10000000000000001), so printed jobs reload exactly.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace hopstab::cli {

inline std::string ShortestText(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[64];
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(b, sizeof b, "%.*g", p, v);
    if (std::strtod(b, nullptr) == v) break;
  }
  return b;
}

// A value converted back to the unit a job wrote it in (v_SI / factor): 15 significant
// digits, what a user writes (120 deg, not the 119.99999999999999 the division leaves).
inline std::string WrittenText(double si, double factor) {
  if (factor == 1.0) return ShortestText(si);
  char b[64];
  std::snprintf(b, sizeof b, "%.15g", si / factor);
  return b;
}

}  // namespace hopstab::cli
