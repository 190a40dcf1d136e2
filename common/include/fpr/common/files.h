// Questions about a path that a user or a file gave us, without
// exceptions: std::filesystem's own throw filesystem_error for a path that
// cannot be looked at (a name too long, a folder without permission, a loop
// of links), which no loader catches. Such a path is answered as absent, so
// that the caller's "no such file: PATH" names it (found by the scenario
// fuzz target: a robot path of 4000 characters escaped LoadScenario).
#pragma once

#include <filesystem>
#include <system_error>

namespace fpr {

inline bool PathExists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::exists(p, ec);
}
inline bool IsDirectory(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_directory(p, ec);
}
inline bool IsRegularFile(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec);
}

}  // namespace fpr

#include <cstddef>
#include <string>
#include <string_view>

namespace fpr {

// A file descriptor closed on scope exit unless released.
class UniqueFd {
 public:
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd();
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  int get() const { return fd_; }
  int release() {
    const int f = fd_;
    fd_ = -1;
    return f;
  }

 private:
  int fd_;
};

// The largest configuration file a loader reads (a robot, a drone, a
// scenario: a few kilobytes; a study plan: some hundred). Bounded so that a
// path given by mistake or malice (/dev/zero, a FIFO, a 4 GB log) is refused
// at once rather than read for ever.
inline constexpr std::size_t kMaxConfigFileBytes = 16u << 20;

// Reads `path` whole, if it is a regular file (links followed: a link to a
// regular file is one) of at most `max_bytes`. A folder, a device (/dev/zero,
// /dev/urandom, /dev/null), a FIFO or a socket is refused before a byte is
// read; the open never blocks (a FIFO without a writer). Throws ConfigError
// naming the path, as `what` (e.g. "robot file"), and the reason.
std::string ReadRegularFile(const std::string& path, std::size_t max_bytes, std::string_view what = "file");

// Throws ConfigError unless `path` may be replaced by a file we write: it is
// absent or a regular file. A folder, a symbolic link (whatever it points to:
// a writer never follows one into a device, a folder or another's file), a
// device, a FIFO or a socket is refused, with what it is.
void CheckReplaceable(const std::string& path);

// Writes `content` to `path` whole or not at all: CheckReplaceable first,
// then a new hidden file beside it (O_EXCL | O_NOFOLLOW, given `mode` before
// a byte is in it), fsync, and rename over the old one. On any failure the
// old file is untouched and no temporary is left. Throws ConfigError naming
// `path` and the system's reason.
void WriteFileAtomically(const std::string& path, std::string_view content, unsigned mode = 0644);

// Why writing `path` failed, for a message: the system's reason (errno, as
// the failed call left it), or, when a library reported only "write error"
// (libpng, an ofstream), "No space left on device" if the file system of
// `path` has no space left. Call it right after the failure.
std::string WriteFailureReason(const std::string& path);

}  // namespace fpr
