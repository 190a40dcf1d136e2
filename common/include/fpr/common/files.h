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
