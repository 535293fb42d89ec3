#pragma once
// A run's claim on a folder, so that no two semfuse runs write one folder at
// once and none reads a folder while another writes it. The lock is
// flock(2) on the folder itself (no lock file is left behind), taken without
// waiting: a folder held by another run is an error at once, never a wait.
// The kernel drops the lock when the process ends, however it ends, so a
// killed run never leaves a stale lock. `flock OUT COMMAND` (util-linux)
// takes the same lock from a script, which keeps semfuse out of OUT while
// COMMAND runs.
//
// An exclusive lock is a writer's (OutputFolder holds one on OUT for the
// whole run); shared locks are readers' (`semfuse crf IN`): any number of
// readers, or one writer. A file system without flock (some network file
// systems) gives no lock and no error: the run goes on unprotected.

#include <filesystem>

namespace semfuse::host {

class FolderLock {
 public:
  enum class Mode { shared, exclusive };

  // Locks the existing folder `folder`. Throws std::runtime_error naming it
  // when it is not a folder, cannot be opened, another process holds a
  // conflicting lock ("in use by another semfuse run"), or the folder was
  // removed or replaced while it was being locked.
  FolderLock(const std::filesystem::path& folder, Mode mode);
  ~FolderLock();  // releases the lock
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace semfuse::host
