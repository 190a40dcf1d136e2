// SIGINT and SIGTERM for the flight programs (fpr-drone, fpr-teleop).
//
// Two phases. While the program starts (files, keys, DDS, the camera's open),
// nothing flies, and a call may block in a driver for as long as it likes: a
// GStreamer filesrc or a V4L2 open on a FIFO waits for a writer, and with
// std::signal's restarting handler a Ctrl-C there was counted and never acted
// on (issue 29: Ctrl-C did not stop fpr-drone while it read). So the first
// signal ends the program at once, exit 130, saying so. Once the loop runs
// (LoopRunning()), a signal means what the loop says: fpr-drone lands first
// and leaves at once on the second, fpr-teleop stops; the loop polls with
// timeouts, so it sees the count within a period.
#pragma once

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>

namespace fpr::apps {

class Signals {
 public:
  // Installs the handlers; `program` names the one-line message (a string
  // literal: the handler reads it).
  static void Install(const char* program) {
    program_ = program;
    struct sigaction sa {};
    sa.sa_handler = &Signals::Handle;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;  // the loop's calls resume; it reads count()
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);
  }
  // From here on a signal is counted for the loop, no longer fatal.
  static void LoopRunning() { loop_.store(true); }
  static const std::atomic<int>& count() { return count_; }
  static int Count() { return count_.load(); }

 private:
  static void Handle(int) {
    count_.fetch_add(1);
    if (loop_.load()) return;
    // Async-signal-safe: write(2) and _exit(2) only.
    const char* tail = ": interrupted while starting (nothing was flown)\n";
    if (program_ != nullptr) (void)!::write(STDERR_FILENO, program_, std::strlen(program_));
    (void)!::write(STDERR_FILENO, tail, std::strlen(tail));
    ::_exit(130);
  }
  static inline std::atomic<int> count_{0};
  static inline std::atomic<bool> loop_{false};
  static inline const char* program_ = nullptr;
};

}  // namespace fpr::apps
