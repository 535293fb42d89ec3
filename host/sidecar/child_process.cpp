#include "host/sidecar/child_process.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <thread>

extern char** environ;

namespace semfuse::host {
namespace {

constexpr size_t kStderrKeep = 4096;
// Larger pipes mean fewer wake-ups per megabyte of tensor data; best effort
// (the kernel caps it at /proc/sys/fs/pipe-max-size, 1 MiB by default).
constexpr int kPipeBytes = 1 << 20;

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

void set_nonblocking(int fd) { ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK); }

int ms_until(Deadline deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  if (left.count() <= 0) return 0;
  return left.count() > 1000000 ? 1000000 : static_cast<int>(left.count());
}

// Blocks SIGPIPE on this thread while it lives; a SIGPIPE our write raised
// is taken off the pending set before the old mask returns, so writing to a
// child that died gives EPIPE and never the signal's default (exit).
class SigpipeGuard {
 public:
  SigpipeGuard() {
    sigemptyset(&pipe_);
    sigaddset(&pipe_, SIGPIPE);
    sigset_t pending;
    sigpending(&pending);
    was_pending_ = sigismember(&pending, SIGPIPE) == 1;
    pthread_sigmask(SIG_BLOCK, &pipe_, &old_);
  }
  ~SigpipeGuard() {
    if (raised_ && !was_pending_) {
      const timespec zero{0, 0};
      while (sigtimedwait(&pipe_, nullptr, &zero) == -1 && errno == EINTR) {
      }
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  void raised() { raised_ = true; }

 private:
  sigset_t pipe_, old_;
  bool was_pending_ = false, raised_ = false;
};

}  // namespace

ChildProcess::ChildProcess(std::vector<std::string> argv) : argv_(std::move(argv)) {
  if (argv_.empty()) throw ChildProcessError(ChildProcessError::Kind::start, "no program to start");
  int in[2] = {-1, -1}, out[2] = {-1, -1}, err[2] = {-1, -1};
  // O_CLOEXEC: no other child (nor this one, past its dup2) inherits them.
  if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) {
    const std::string message = errno_text("pipe");
    for (int* p : {in, out, err}) {
      close_fd(p[0]);
      close_fd(p[1]);
    }
    throw ChildProcessError(ChildProcessError::Kind::system, message);
  }
  ::fcntl(in[1], F_SETPIPE_SZ, kPipeBytes);
  ::fcntl(out[1], F_SETPIPE_SZ, kPipeBytes);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in[0], 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err[1], 2);
  // The child starts with default SIGPIPE handling and no blocked signals,
  // whatever this process set for itself.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGPIPE);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  // Its own process group: a Ctrl-C at the terminal reaches only us, and we
  // stop the child in order (an interrupted run then reports the interrupt,
  // not a crashed sidecar). Should we die, it sees end of input and exits.
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETPGROUP);

  std::vector<char*> args;
  for (std::string& a : argv_) args.push_back(a.data());
  args.push_back(nullptr);
  // glibc's posix_spawnp reports a failed exec (ENOENT, EACCES) as its result.
  const int rc = ::posix_spawnp(&pid_, argv_[0].c_str(), &actions, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  close_fd(in[0]);
  close_fd(out[1]);
  close_fd(err[1]);
  if (rc != 0) {
    close_fd(in[1]);
    close_fd(out[0]);
    close_fd(err[0]);
    pid_ = -1;
    reaped_ = true;
    throw ChildProcessError(ChildProcessError::Kind::start,
                            "cannot start " + argv_[0] + ": " + std::strerror(rc));
  }
  stdin_fd_ = in[1];
  stdout_fd_ = out[0];
  stderr_fd_ = err[0];
  set_nonblocking(stdin_fd_);
  set_nonblocking(stdout_fd_);
  set_nonblocking(stderr_fd_);
}

ChildProcess::~ChildProcess() {
  try {
    stop(std::chrono::milliseconds(500));
  } catch (...) {
  }
}

void ChildProcess::drain_stderr() {
  if (stderr_fd_ < 0) return;
  char buffer[4096];
  while (true) {
    const ssize_t got = ::read(stderr_fd_, buffer, sizeof buffer);
    if (got > 0) {
      stderr_tail_.append(buffer, static_cast<size_t>(got));
      if (stderr_tail_.size() > 2 * kStderrKeep) stderr_tail_.erase(0, stderr_tail_.size() - kStderrKeep);
      continue;
    }
    if (got == 0) close_fd(stderr_fd_);  // the child closed it (exited)
    return;                              // EAGAIN: nothing more for now
  }
}

void ChildProcess::write_all(const void* data, size_t n, Deadline deadline) {
  if (stdin_fd_ < 0) throw ChildProcessError(ChildProcessError::Kind::closed, "its input is closed");
  SigpipeGuard guard;
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t put = ::write(stdin_fd_, p, n);
    if (put > 0) {
      p += put;
      n -= static_cast<size_t>(put);
      continue;
    }
    if (put < 0 && errno == EPIPE) {
      guard.raised();
      throw ChildProcessError(ChildProcessError::Kind::closed, "it closed its input");
    }
    if (put < 0 && errno != EAGAIN && errno != EINTR) {
      throw ChildProcessError(ChildProcessError::Kind::system, errno_text("write"));
    }
    // Full pipe: wait for room, draining stderr meanwhile (a child blocked
    // on a full stderr would never read its stdin).
    pollfd fds[2] = {{stdin_fd_, POLLOUT, 0}, {stderr_fd_, POLLIN, 0}};
    const int timeout = ms_until(deadline);
    if (timeout == 0) throw ChildProcessError(ChildProcessError::Kind::timeout, "writing timed out");
    if (::poll(fds, stderr_fd_ >= 0 ? 2 : 1, timeout) < 0 && errno != EINTR) {
      throw ChildProcessError(ChildProcessError::Kind::system, errno_text("poll"));
    }
    if (stderr_fd_ >= 0 && fds[1].revents) drain_stderr();
  }
}

void ChildProcess::read_exact(void* data, size_t n, Deadline deadline) {
  if (stdout_fd_ < 0) throw ChildProcessError(ChildProcessError::Kind::closed, "its output is closed");
  char* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t got = ::read(stdout_fd_, p, n);
    if (got > 0) {
      p += got;
      n -= static_cast<size_t>(got);
      continue;
    }
    if (got == 0) throw ChildProcessError(ChildProcessError::Kind::closed, "it closed its output");
    if (errno != EAGAIN && errno != EINTR) throw ChildProcessError(ChildProcessError::Kind::system, errno_text("read"));
    pollfd fds[2] = {{stdout_fd_, POLLIN, 0}, {stderr_fd_, POLLIN, 0}};
    const int timeout = ms_until(deadline);
    if (timeout == 0) throw ChildProcessError(ChildProcessError::Kind::timeout, "reading timed out");
    if (::poll(fds, stderr_fd_ >= 0 ? 2 : 1, timeout) < 0 && errno != EINTR) {
      throw ChildProcessError(ChildProcessError::Kind::system, errno_text("poll"));
    }
    if (stderr_fd_ >= 0 && fds[1].revents) drain_stderr();
  }
}

void ChildProcess::close_input() { close_fd(stdin_fd_); }

bool ChildProcess::exited() {
  if (reaped_) return true;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    reaped_ = true;
    wait_status_ = status;
  }
  return reaped_;
}

bool ChildProcess::wait_for_exit(std::chrono::milliseconds timeout) {
  const Deadline deadline = std::chrono::steady_clock::now() + timeout;
  while (!exited()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    drain_stderr();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

std::string ChildProcess::stop(std::chrono::milliseconds grace) {
  close_input();
  if (!wait_for_exit(grace)) {
    ::kill(pid_, SIGTERM);
    if (!wait_for_exit(grace)) return kill_now();
  }
  drain_stderr();
  close_fd(stdout_fd_);
  close_fd(stderr_fd_);
  return exit_description();
}

std::string ChildProcess::kill_now() {
  close_input();
  if (!reaped_) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    reaped_ = true;
    wait_status_ = status;
  }
  drain_stderr();
  close_fd(stdout_fd_);
  close_fd(stderr_fd_);
  return exit_description();
}

std::string ChildProcess::exit_description() const {
  if (!reaped_) return "is running";
  if (pid_ < 0) return "never started";
  if (WIFEXITED(wait_status_)) return "exited with status " + std::to_string(WEXITSTATUS(wait_status_));
  if (WIFSIGNALED(wait_status_)) {
    const int sig = WTERMSIG(wait_status_);
    const char* name = sigabbrev_np(sig);
    return "was killed by signal " + std::to_string(sig) + (name ? std::string(" (SIG") + name + ")" : "");
  }
  return "ended (status " + std::to_string(wait_status_) + ")";
}

std::string ChildProcess::stderr_tail() {
  drain_stderr();
  std::string tail = stderr_tail_.size() > kStderrKeep ? stderr_tail_.substr(stderr_tail_.size() - kStderrKeep)
                                                       : stderr_tail_;
  while (!tail.empty() && (tail.back() == '\n' || tail.back() == ' ' || tail.back() == '\r')) tail.pop_back();
  return tail;
}

}  // namespace semfuse::host
