// Child processes started from an argument vector, never through a shell: a
// path or a name given by a user is one argument, whatever characters it
// holds. Each child leads its own process group so that stopping it stops
// whatever it started too; a ChildProcess that goes out of scope while its
// child runs kills the group and reaps it, so that no program of the toolkit
// leaves a process behind, also on an exception.
//
// This is operating-system I/O, as files are: it reads the monotonic clock
// for timeouts, which the core libraries never do.
#pragma once

#include <sys/types.h>
#include <optional>
#include <string>
#include <vector>

namespace fpr::io {

struct ProcessOptions {
  // (A constructor rather than an aggregate, so that {out, err} keeps
  // meaning what it always has.)
  ProcessOptions(std::string stdout_file = {}, std::string stderr_file = {}, std::string stdin_file = {})
      : stdout_path(std::move(stdout_file)), stderr_path(std::move(stderr_file)), stdin_path(std::move(stdin_file)) {}
  std::string stdout_path;  // empty: the parent's; else the file, created or truncated
  std::string stderr_path;  // empty: the parent's; the same path as stdout_path: both into it
  std::string stdin_path;   // empty: the parent's; else the file or terminal (a pty for keyboard tests)
};

// How a child ended: its exit code, or the signal that killed it.
struct ExitStatus {
  int code = -1;
  int signal = 0;
  bool timed_out = false;  // killed by us when its time ran out
  bool Ok() const { return signal == 0 && code == 0; }
  std::string Describe() const;  // "exit code 2", "killed by signal 9 (Killed)", "timed out after ..."
};

class ChildProcess {
 public:
  // argv[0] is searched on PATH when it has no '/'. Throws ConfigError
  // naming the program when it cannot be started (not found, not
  // executable, an output file that cannot be opened).
  static ChildProcess Start(const std::vector<std::string>& argv, const ProcessOptions& options = {});

  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  // Kills the group (SIGKILL) if the child still runs, and reaps it.
  ~ChildProcess();

  // Waits for the child; with a timeout, gives up after it (nullopt: still
  // running). Once it has ended, returns the same status again.
  std::optional<ExitStatus> Wait(std::optional<double> timeout_s = std::nullopt);
  // Sends `signal` to the child's whole process group (if it still runs).
  void Signal(int signal);
  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0 && !status_; }

 private:
  explicit ChildProcess(pid_t pid) : pid_(pid) {}
  pid_t pid_ = -1;
  std::optional<ExitStatus> status_;
};

// Starts, waits, and after `timeout_s` kills the group (SIGTERM, then
// SIGKILL 1 s later); the status says which.
ExitStatus RunProcess(const std::vector<std::string>& argv, const ProcessOptions& options = {},
                      std::optional<double> timeout_s = std::nullopt);

}  // namespace fpr::io
