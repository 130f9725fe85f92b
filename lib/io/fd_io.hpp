// Whole reads and writes at an offset of an open file: pread / pwrite until every byte is
// done, retrying EINTR. Shared by the seal, the file written beside the sweep and the reader
// of a journal of references.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hopstab::io {

// False on an error (errno set) or an end of file before `n` bytes (errno 0).
bool ReadAll(int fd, std::uint64_t off, void* buf, size_t n);
// False on an error (errno set; 0 when the file took nothing).
bool WriteAll(int fd, std::uint64_t off, const void* buf, size_t n);

}  // namespace hopstab::io
