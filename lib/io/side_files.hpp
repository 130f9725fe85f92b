// Files written beside an output (temporaries, the lock): never through a symlink, never
// under a name another process could have chosen first.
//
// In a shared results folder another user can plant OUT.h5.tmp -> ~victim/file; a writer that
// opened that name with O_CREAT|O_TRUNC would clobber the target. Temporaries here get a name
// no one can predict (host, pid, random) and are created with O_CREAT|O_EXCL|O_NOFOLLOW, which
// fails rather than follow or reuse anything already there.
#pragma once

#include <string>

namespace hopstab::io {

// Creates an empty file `base.<host>.<pid>.<random hex>` (mode 0644) with O_EXCL|O_NOFOLLOW
// and returns its name. Throws RuntimeFailure naming `base` if that fails ten times.
std::string CreateUniqueTemp(const std::string& base);

// Opens (creating if absent) a side file for reading and writing, refusing a symlink or
// anything that is not a regular file. Returns the fd; throws RuntimeFailure naming the file.
int OpenSideFile(const std::string& path, int extra_flags = 0);

}  // namespace hopstab::io
