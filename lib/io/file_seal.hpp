// The seal of a result file: a CRC-32 over every byte of the file, kept in the file's HDF5
// user block (the first kSealBytes bytes, which HDF5 reserves for the application and never
// reads), so any damage anywhere (metadata, global heap, raw data, truncation) is found before
// HDF5 parses a single byte of it (docs/SCHEMA.md, "Seal").
//
// HDF5's own metadata checksums (superblock v2+, object header v2) would not cover raw data
// nor the global heap that holds variable-length strings, and a crafted or damaged object
// header can crash HDF5 1.10 before any checksum of ours could be consulted; hence one
// checksum of the whole file, checked first.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hopstab::io {

// Size of the user block that holds the seal (a power of two >= 512, as HDF5 requires).
constexpr std::uint64_t kSealBytes = 512;

// A byte range of a file whose CRC-32 is already known (its writer computed it from memory).
struct KnownCrc {
  std::uint64_t offset = 0, length = 0;
  std::uint32_t crc = 0;
};

// Writes the seal of the closed HDF5 file at `path` (created with a kSealBytes user block).
// The ranges in `known` (sorted, disjoint, after the user block) are taken on trust instead
// of read back. Throws RuntimeFailure on I/O errors.
void SealFile(const std::string& path, const std::vector<KnownCrc>& known = {});

enum class SealState {
  kSealed,    // seal present and the file matches it
  kUnsealed,  // an HDF5 file without a user block (written before seals): nothing to check
};

// Checks the seal of the file open on `fd` (named `path` in messages). Throws RuntimeFailure,
// one line naming the file, if the file is sealed but does not match (damaged, truncated,
// modified after hopstab wrote it) or is neither sealed nor a plain HDF5 file.
SealState VerifySeal(int fd, const std::string& path);

}  // namespace hopstab::io
