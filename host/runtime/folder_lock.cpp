#include "host/runtime/folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace semfuse::host {

FolderLock::FolderLock(const std::filesystem::path& folder, Mode mode) {
  const std::string name = folder.string();
  fd_ = ::open(name.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd_ < 0) {
    const int error = errno;
    if (error == ENOTDIR) throw std::runtime_error(name + ": not a folder");
    if (error == ENOENT) throw std::runtime_error(name + ": no such folder");
    throw std::runtime_error(name + ": cannot open the folder: " + std::strerror(error));
  }
  const int operation = (mode == Mode::exclusive ? LOCK_EX : LOCK_SH) | LOCK_NB;
  int locked;
  do {
    locked = ::flock(fd_, operation);
  } while (locked != 0 && errno == EINTR);
  if (locked != 0) {
    const int error = errno;
    if (error == EWOULDBLOCK) {
      ::close(fd_);
      fd_ = -1;
      throw std::runtime_error(name + (mode == Mode::exclusive
                                           ? ": in use by another semfuse run (the folder is locked); wait for it to "
                                             "end or choose another folder"
                                           : ": another semfuse run is writing this folder (it is locked); wait for it "
                                             "to end"));
    }
    // ENOLCK, EOPNOTSUPP, EINVAL: a file system without flock. No lock, no
    // error: refusing would make such folders unusable.
  }
  // A run that failed may remove the folder it created between our open()
  // and flock(): then the lock holds a folder no path leads to.
  struct stat held {}, now {};
  if (::fstat(fd_, &held) != 0 || ::stat(name.c_str(), &now) != 0 || held.st_dev != now.st_dev ||
      held.st_ino != now.st_ino) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(name + ": removed or replaced (by another semfuse run?) while being locked; run again");
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the only descriptor releases the lock
}

}  // namespace semfuse::host
