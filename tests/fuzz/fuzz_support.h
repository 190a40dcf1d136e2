// What the fuzz targets share: a private scratch folder for the loaders
// that take a path (the real entry points read files; the input goes
// through a file so their whole path runs), and the multi-file input of
// the sequence target.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace fpr::fuzz {

// A property the code under test must keep whatever the input: on failure
// it says which, then stops as a crash would (libFuzzer keeps the input).
inline void Require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz: property violated: %s\n", what);
  __builtin_trap();
}

// A folder of this process's own, made once (libFuzzer's -fork and -jobs
// run several processes side by side), removed at exit.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() / ("fpr-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(ScratchDir(), ec);
    });
    return d;
  }();
  return dir;
}

// Writes `bytes` to `name` in the scratch folder; returns the path.
inline std::string WriteScratch(const std::string& name, std::string_view bytes) {
  const std::filesystem::path p = ScratchDir() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p.string();
}

// A multi-file input: parts that begin with a line "@@file NAME" (NAME a
// plain file name, or "images/NAME"), e.g. a whole sequence dataset in one
// input that the mutator can change anywhere. Text before the first marker
// is ignored.
struct NamedPart {
  std::string name;
  std::string_view bytes;
};
inline std::vector<NamedPart> SplitFiles(std::string_view input) {
  constexpr std::string_view kMarker = "@@file ";
  std::vector<NamedPart> parts;
  std::size_t at = input.find(kMarker);
  while (at != std::string_view::npos) {
    const std::size_t name_begin = at + kMarker.size();
    const std::size_t eol = input.find('\n', name_begin);
    if (eol == std::string_view::npos) break;
    const std::size_t next = input.find(kMarker, eol + 1);
    const std::string_view body = input.substr(eol + 1, next == std::string_view::npos ? next : next - eol - 1);
    std::string name(input.substr(name_begin, eol - name_begin));
    // Only names inside the folder: the harness must not write elsewhere.
    const bool safe = !name.empty() && name.size() < 64 && name.find("..") == std::string::npos &&
                      name.front() != '/' && name.find('\0') == std::string::npos;
    if (safe) parts.push_back({std::move(name), body});
    at = next;
  }
  return parts;
}

}  // namespace fpr::fuzz
