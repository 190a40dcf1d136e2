// One ending for every program: the reason on one line of stderr, the exit
// code by the failure's grade (fpr/common/error.h, docs/formats.md).
#pragma once

#include <cstdio>
#include <exception>
#include <new>

#include "fpr/common/error.h"

namespace fpr::apps {

inline int Fail(const char* program, const std::exception& e) {
  if (dynamic_cast<const std::bad_alloc*>(&e) != nullptr) {
    // Not std::bad_alloc's bare name: what the user can do about it.
    std::fprintf(stderr, "%s: out of memory (an input larger than this machine can hold: check its sizes)\n", program);
    return kExitBadInput;
  }
  const int code = ExitCodeOf(e);
  std::fprintf(stderr, "%s: %s%s\n", program, code == kExitBug ? "internal error, please report: " : "", e.what());
  return code;
}

}  // namespace fpr::apps
