// Checked size arithmetic: grid sizes, field shapes and byte counts come from job files and
// result files, so a product of them may wrap past 2^64 (axes of 2^32 x 2^32 points once
// validated as a small grid, issue 18). Every product of sizes goes through these.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace hopstab {

// a * b, or false (and *out untouched) when it does not fit in 64 bits.
inline bool MulFits(std::uint64_t a, std::uint64_t b, std::uint64_t* out) {
  std::uint64_t r;
  if (__builtin_mul_overflow(a, b, &r)) return false;
  *out = r;
  return true;
}
inline bool AddFits(std::uint64_t a, std::uint64_t b, std::uint64_t* out) {
  std::uint64_t r;
  if (__builtin_add_overflow(a, b, &r)) return false;
  *out = r;
  return true;
}

// a * b; throws std::overflow_error naming `what` when it wraps (a programming error or a
// size that passed no check: callers that take sizes from input check with MulFits first).
inline std::uint64_t MulOrThrow(std::uint64_t a, std::uint64_t b, const char* what) {
  std::uint64_t r;
  if (!MulFits(a, b, &r)) throw std::overflow_error(std::string(what) + ": more than 2^64");
  return r;
}
inline std::uint64_t AddOrThrow(std::uint64_t a, std::uint64_t b, const char* what) {
  std::uint64_t r;
  if (!AddFits(a, b, &r)) throw std::overflow_error(std::string(what) + ": more than 2^64");
  return r;
}

}  // namespace hopstab
