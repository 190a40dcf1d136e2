#include "fpr/io/process.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <thread>

#include "fpr/common/config.h"

extern char** environ;

namespace fpr::io {

std::string ExitStatus::Describe() const {
  if (timed_out) return "timed out and was stopped";
  if (signal != 0) return "killed by signal " + std::to_string(signal) + " (" + strsignal(signal) + ")";
  return "exit code " + std::to_string(code);
}

namespace {

// posix_spawn's file actions, freed on every path.
struct FileActions {
  posix_spawn_file_actions_t a;
  FileActions() { posix_spawn_file_actions_init(&a); }
  ~FileActions() { posix_spawn_file_actions_destroy(&a); }
};

struct Attributes {
  posix_spawnattr_t a;
  Attributes() { posix_spawnattr_init(&a); }
  ~Attributes() { posix_spawnattr_destroy(&a); }
};

ExitStatus FromWaitStatus(int status) {
  ExitStatus s;
  if (WIFEXITED(status)) s.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) s.signal = WTERMSIG(status);
  return s;
}

}  // namespace

ChildProcess ChildProcess::Start(const std::vector<std::string>& argv, const ProcessOptions& options) {
  if (argv.empty() || argv[0].empty()) throw ConfigError("a child process needs a program to run");
  // The output files are opened here, not in the child, so that a path that
  // cannot be written is our error, named, rather than the child's.
  FileActions actions;
  std::vector<int> opened;
  const auto open_to = [&](const std::string& path, int fd) {
    if (path.empty()) return;
    const int out = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out < 0) {
      for (int o : opened) ::close(o);
      throw ConfigError(path + ": cannot write (" + std::strerror(errno) + ")");
    }
    opened.push_back(out);
    posix_spawn_file_actions_adddup2(&actions.a, out, fd);
  };
  if (!options.stdin_path.empty()) {
    const int in = ::open(options.stdin_path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (in < 0)
      throw ConfigError(options.stdin_path + ": cannot open as the child's input (" + std::strerror(errno) + ")");
    opened.push_back(in);
    posix_spawn_file_actions_adddup2(&actions.a, in, STDIN_FILENO);
  }
  open_to(options.stdout_path, STDOUT_FILENO);
  if (!options.stderr_path.empty() && options.stderr_path == options.stdout_path) {
    posix_spawn_file_actions_adddup2(&actions.a, STDOUT_FILENO, STDERR_FILENO);
  } else {
    open_to(options.stderr_path, STDERR_FILENO);
  }
  Attributes attr;
  // Its own process group (pgid = its pid), default signal handling.
  posix_spawnattr_setpgroup(&attr.a, 0);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigdefault(&attr.a, &defaults);
  posix_spawnattr_setflags(&attr.a, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int err = posix_spawnp(&pid, argv[0].c_str(), &actions.a, &attr.a, args.data(), environ);
  for (int o : opened) ::close(o);
  if (err != 0) throw ConfigError(argv[0] + ": cannot start (" + std::strerror(err) + ")");
  return ChildProcess(pid);
}

ChildProcess::ChildProcess(ChildProcess&& other) noexcept : pid_(other.pid_), status_(other.status_) {
  other.pid_ = -1;
}

ChildProcess& ChildProcess::operator=(ChildProcess&& other) noexcept {
  if (this != &other) {
    this->~ChildProcess();
    pid_ = other.pid_;
    status_ = other.status_;
    other.pid_ = -1;
  }
  return *this;
}

ChildProcess::~ChildProcess() {
  if (!running()) return;
  Signal(SIGKILL);
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
}

void ChildProcess::Signal(int signal) {
  if (running()) ::kill(-pid_, signal);
}

std::optional<ExitStatus> ChildProcess::Wait(std::optional<double> timeout_s) {
  if (status_ || pid_ <= 0) return status_;
  int status = 0;
  if (!timeout_s) {
    pid_t r;
    while ((r = ::waitpid(pid_, &status, 0)) < 0 && errno == EINTR) {
    }
    if (r == pid_) status_ = FromWaitStatus(status);
    return status_;
  }
  // Polled: waitpid has no timeout, and a SIGCHLD handler would be the
  // whole program's business.
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(*timeout_s);
  for (;;) {
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      status_ = FromWaitStatus(status);
      return status_;
    }
    if (r < 0 && errno != EINTR) return status_;
    if (std::chrono::steady_clock::now() >= end) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

ExitStatus RunProcess(const std::vector<std::string>& argv, const ProcessOptions& options,
                      std::optional<double> timeout_s) {
  ChildProcess child = ChildProcess::Start(argv, options);
  if (const std::optional<ExitStatus> s = child.Wait(timeout_s)) return *s;
  child.Signal(SIGTERM);
  std::optional<ExitStatus> s = child.Wait(1.0);
  if (!s) {
    child.Signal(SIGKILL);
    s = child.Wait();
  }
  ExitStatus out = s.value_or(ExitStatus{});
  out.timed_out = true;
  return out;
}

}  // namespace fpr::io
