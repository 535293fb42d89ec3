#pragma once
// A child process with pipes on its stdin, stdout and stderr: started with
// posix_spawnp, written and read with deadlines (poll), stopped and reaped.
// Everything the child writes to stderr is drained while we wait on its
// stdout (so it can never block on a full stderr pipe) and the last few
// kilobytes are kept for error messages. A write to a child that has gone
// raises no SIGPIPE: it fails with ChildProcessError{closed}. The child runs
// in its own process group, so a terminal's Ctrl-C goes to the parent only.
//
// One thread at a time may use an object.

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace semfuse::host {

class ChildProcessError : public std::runtime_error {
 public:
  enum class Kind {
    start,    // the program could not be started (not found, not executable)
    timeout,  // the deadline passed before the read or write completed
    closed,   // the child closed its end (exited, crashed): EOF or EPIPE
    system,   // another system call failure
  };
  ChildProcessError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

using Deadline = std::chrono::steady_clock::time_point;

class ChildProcess {
 public:
  // Starts argv[0] (searched in PATH when it has no '/') with argv. Throws
  // ChildProcessError{start} when it cannot be started.
  explicit ChildProcess(std::vector<std::string> argv);
  // Stops the child if it is still running (stop() with a short grace).
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Writes all `n` bytes to the child's stdin before `deadline`.
  void write_all(const void* data, size_t n, Deadline deadline);
  // Reads exactly `n` bytes from the child's stdout before `deadline`.
  void read_exact(void* data, size_t n, Deadline deadline);
  // Closes the child's stdin (it sees end of input).
  void close_input();

  // Waits up to `grace` for the child to exit (after closing its stdin),
  // then sends SIGTERM, waits up to `grace` again, then SIGKILL; reaps it.
  // Returns how it ended (exit_description()). Idempotent.
  std::string stop(std::chrono::milliseconds grace);
  // Kills the child at once (SIGKILL) and reaps it.
  std::string kill_now();
  // Whether it has exited (reaping it if so); non-blocking.
  bool exited();
  // "exited with status N" / "was killed by signal N (NAME)" once reaped,
  // "is running" before.
  std::string exit_description() const;

  // The last few kilobytes the child wrote to stderr, trimmed.
  std::string stderr_tail();
  pid_t pid() const { return pid_; }
  const std::vector<std::string>& argv() const { return argv_; }

 private:
  void drain_stderr();
  bool wait_for_exit(std::chrono::milliseconds timeout);

  std::vector<std::string> argv_;
  pid_t pid_ = -1;
  int stdin_fd_ = -1, stdout_fd_ = -1, stderr_fd_ = -1;
  bool reaped_ = false;
  int wait_status_ = 0;
  std::string stderr_tail_;
};

}  // namespace semfuse::host
