#include "fpr/io/output.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "fpr/common/config.h"

namespace fpr::io {

namespace fs = std::filesystem;

void PrepareRunFolder(const std::string& dir, const std::vector<std::string>& outputs, bool force,
                      const std::string& option) {
  const fs::path d(dir);
  if (fs::exists(d) && !fs::is_directory(d)) throw ConfigError(option + " " + dir + ": is a file, not a folder");
  std::string found;
  for (const std::string& name : outputs) {
    if (fs::exists(d / name)) found += (found.empty() ? "" : ", ") + name;
  }
  if (!found.empty() && !force) {
    throw ConfigError(option + " " + dir + ": already holds a run (" + found +
                      "); give another folder, or --force to replace it");
  }
  std::error_code ec;
  fs::create_directories(d, ec);
  if (ec) throw ConfigError(option + " " + dir + ": cannot create (" + ec.message() + ")");
  // Forced: the old run goes, its completion marker first, so that neither
  // a half-removed old run nor a new one stopped early reads as complete.
  for (const std::string& name : outputs) {
    fs::remove(d / name, ec);
    if (ec) throw ConfigError((d / name).string() + ": cannot replace (" + ec.message() + ")");
  }
}

}  // namespace fpr::io
