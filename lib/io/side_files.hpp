// Files written beside an output (temporaries, the lock): never through a symlink, never
// under a name another process could have chosen first.
//
// In a shared results folder another user can plant OUT.h5.tmp -> ~victim/file; a writer that
// opened that name with O_CREAT|O_TRUNC would clobber the target. Temporaries here get a name
// no one can predict (host, pid, random) and are created with O_CREAT|O_EXCL|O_NOFOLLOW, which
// fails rather than follow or reuse anything already there.
#pragma once

#include <cerrno>
#include <string>

#include "common/errors.hpp"

namespace hopstab::io {

// A failed create, with its errno (a full disk is exit 3, a folder one may not write exit 4).
class CreateError : public RuntimeFailure {
 public:
  CreateError(const std::string& what, int err) : RuntimeFailure(what), error(err) {}
  int error;
};

// True for the errors of a full disk or quota (ENOSPC, EDQUOT, EFBIG), as opposed to a file
// or folder one may not write (EACCES, EROFS, EPERM).
inline bool IsNoSpace(int err) { return err == ENOSPC || err == EDQUOT || err == EFBIG; }

// Creates an empty file `base.<host>.<pid>.<random hex>` (mode 0644) with O_EXCL|O_NOFOLLOW
// and returns its name. Throws CreateError naming `base` if that fails ten times.
std::string CreateUniqueTemp(const std::string& base);

// Writes `bytes` as the file `path`, whole or not at all: into a CreateUniqueTemp beside it,
// fsync'd, then renamed over `path`. On failure the temporary is removed and a RuntimeFailure
// names `path` and the system's reason (CreateError when the temporary cannot be created).
void WriteWholeFile(const std::string& path, const std::string& bytes);

// Makes a rename or a create in the folder holding `path` durable (fsync of the folder).
// Throws RuntimeFailure naming the folder and the system's reason.
void SyncFolderOf(const std::string& path);

// Removes what a killed writer left of CreateUniqueTemp(base): names base.<host>.<pid>.<16 hex
// digits> exactly (nothing else beside it), regular files (never a symlink: lstat), owned by
// this user. Only for a process that holds the output's lock, so no live writer owns them.
// Returns how many were removed; errors are ignored (the files are only clutter).
int RemoveStaleTemps(const std::string& base);

// The path an output is really written at: `output` itself, or the target of a symlink named
// `output` (resolved through every link). The snapshot is renamed into place, which would
// replace a link by a regular file beside the link's target (whose lock a run through the
// real path takes), so a run through the link and one through the target wrote different
// files under one lock. Every side file then sits beside the real file too.
std::string RealOutputPath(const std::string& output);

// Opens (creating if absent) a side file for reading and writing, refusing a symlink or
// anything that is not a regular file. Returns the fd; throws RuntimeFailure naming the file
// (CreateError, with the errno, when the open itself failed).
int OpenSideFile(const std::string& path, int extra_flags = 0);

}  // namespace hopstab::io
