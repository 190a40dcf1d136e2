// Data files given by name (data/<kind>/NAME.yaml), installed next to the
// binary (../share/fpr) or in the source tree: shared by the commands.
#pragma once

#include <filesystem>
#include <string>

#include "fpr/common/config.h"

namespace fpr::apps {

inline std::string ResolveData(const std::string& arg, const char* kind, const char* noun, const char* argv0) {
  namespace fs = std::filesystem;
  // A regular file by that path wins; a directory of the same name (say the
  // --out folder of an earlier `fpr-sim --scenario experiment1 --out
  // experiment1`) does not hide the shipped file.
  if (fs::is_regular_file(arg)) return arg;
  if (fs::is_directory(arg) && (arg.find('/') != std::string::npos || arg.find(".yaml") != std::string::npos)) {
    throw ConfigError(arg + ": is a directory, not a " + noun + " file");
  }
  if (arg.find('/') == std::string::npos && arg.find(".yaml") == std::string::npos) {
    const fs::path exe_dir = fs::absolute(argv0).parent_path();
    for (const fs::path& dir : {exe_dir / "../share/fpr" / kind, fs::path(FPR_SOURCE_DIR) / "data" / kind}) {
      if (fs::exists(dir / (arg + ".yaml"))) return (dir / (arg + ".yaml")).lexically_normal().string();
    }
    throw ConfigError(std::string("no ") + noun + " named '" + arg + "' (looked for " + arg + ".yaml in data/" + kind +
                      ")");
  }
  throw ConfigError(arg + ": no such file");
}

}  // namespace fpr::apps
