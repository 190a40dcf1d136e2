// Grades of failure, as Drake has them, so that a caller (and a user reading
// an exit code) can tell them apart:
// - ConfigError (config.h): a file, key or value is wrong; the message names it.
// - InsufficientData: the input is well formed but cannot support the result
//   asked for (too few usable views, no pose in any image); more or better
//   data would.
// - InvariantError, thrown by FPR_INVARIANT: a condition the code itself
//   guarantees does not hold, i.e. a bug; the message names the file, line
//   and condition.
// Programs map them to one exit-code convention (docs/formats.md).
#pragma once

#include <stdexcept>
#include <string>

namespace fpr {

class InsufficientData : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InvariantError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace internal {
[[noreturn]] inline void ThrowInvariant(const char* condition, const char* file, int line, const std::string& what) {
  throw InvariantError(std::string(file) + ":" + std::to_string(line) + ": invariant '" + condition +
                       "' does not hold: " + what);
}
}  // namespace internal

// The exit codes of the toolkit's programs (docs/formats.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitPartial = 1;   // done, but some inputs failed or the result fails its check
inline constexpr int kExitBadInput = 2;  // bad input, or data that cannot support the result
inline constexpr int kExitBug = 3;       // a broken invariant
inline int ExitCodeOf(const std::exception& e) {
  return dynamic_cast<const InvariantError*>(&e) != nullptr ? kExitBug : kExitBadInput;
}

}  // namespace fpr

// Checks a condition the code guarantees; throws InvariantError when it fails.
#define FPR_INVARIANT(condition, what)                                                         \
  do {                                                                                         \
    if (!(condition)) ::fpr::internal::ThrowInvariant(#condition, __FILE__, __LINE__, (what)); \
  } while (false)
