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

namespace {

std::string Reason() { return std::strerror(errno); }

}  // namespace

void WriteFileAtomically(const std::string& path, std::string_view content) {
  const fs::path target(path);
  if (fs::is_directory(target)) throw ConfigError(path + ": is a folder, not a file to write");
  // Beside the target (rename is atomic only within one file system),
  // hidden, and unique to this process.
  const fs::path tmp = target.parent_path() / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw ConfigError(path + ": cannot write (" + Reason() + ")");
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? Reason() : "nothing written";
      ::close(fd);
      ::unlink(tmp.c_str());
      throw ConfigError(path + ": cannot write (" + why + ")");
    }
    done += static_cast<std::size_t>(n);
  }
  // fsync: a full disk or a quota is reported here on file systems that
  // delay allocation, rather than lost after a successful close.
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = Reason();
    ::unlink(tmp.c_str());
    throw ConfigError(path + ": cannot write (" + why + ")");
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string why = Reason();
    ::unlink(tmp.c_str());
    throw ConfigError(path + ": cannot write (" + why + ")");
  }
}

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
