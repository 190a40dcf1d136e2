#include "fpr/common/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "fpr/common/config.h"

namespace fpr {
namespace {

std::string Reason(int e) { return std::strerror(e); }

// What a file that is not a regular one is, for a message.
const char* KindOf(mode_t m) {
  if (S_ISDIR(m)) return "a folder";
  if (S_ISLNK(m)) return "a symbolic link";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

}  // namespace

UniqueFd::~UniqueFd() {
  if (fd_ >= 0) ::close(fd_);
}

std::string ReadRegularFile(const std::string& path, std::size_t max_bytes, std::string_view what) {
  const std::string& name = path;
  // O_NONBLOCK: opening a FIFO for reading does not wait for a writer; it is
  // refused below like any other non-regular file.
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY));
  if (fd.get() < 0) {
    const int e = errno;
    if (e == ENOENT) throw ConfigError(name + ": cannot open: no such file");
    throw ConfigError(name + ": cannot open (" + Reason(e) + ")");
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) throw ConfigError(name + ": cannot read (" + Reason(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw ConfigError(name + ": is a folder, not a " + std::string(what));
  if (!S_ISREG(st.st_mode)) {
    throw ConfigError(name + ": is " + KindOf(st.st_mode) + ", not a regular file: refused (give a " +
                      std::string(what) + ")");
  }
  if (static_cast<std::size_t>(st.st_size) > max_bytes) {
    throw ConfigError(name + ": is " + std::to_string(st.st_size) + " bytes, more than the " +
                      std::to_string(max_bytes) + " it may be: refused");
  }
  std::string text;
  text.resize(static_cast<std::size_t>(st.st_size));
  std::size_t done = 0;
  for (;;) {
    if (done == text.size()) {
      // It may have grown since fstat: read on, to the bound.
      if (text.size() > max_bytes) {
        throw ConfigError(name + ": grew past the " + std::to_string(max_bytes) + " bytes it may be: refused");
      }
      text.resize(text.size() + 4096);
    }
    const ssize_t n = ::read(fd.get(), text.data() + done, text.size() - done);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n < 0) throw ConfigError(name + ": read error (" + Reason(errno) + ")");
    if (n == 0) break;
    done += static_cast<std::size_t>(n);
  }
  text.resize(done);
  return text;
}

void CheckReplaceable(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw ConfigError(path + ": cannot write (" + Reason(errno) + ")");
  }
  if (S_ISDIR(st.st_mode)) throw ConfigError(path + ": is a folder, not a file to write");
  if (!S_ISREG(st.st_mode)) {
    throw ConfigError(path + ": is " + KindOf(st.st_mode) +
                      ": refused (only a regular file is replaced; give another path)");
  }
}

void WriteFileAtomically(const std::string& path, std::string_view content, unsigned mode) {
  CheckReplaceable(path);
  // Beside the target (rename is atomic only within one file system),
  // hidden, and unique to this process. Built piecewise: GCC 12 at -O3
  // reports a false -Wrestrict on a chain of string concatenations (GCC bug
  // 105651), which stopped the release build.
  const std::size_t slash = path.rfind('/');
  std::string tmp = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
  tmp += '.';
  tmp += slash == std::string::npos ? path : path.substr(slash + 1);
  tmp += ".tmp-";
  tmp += std::to_string(::getpid());
  const int flags = O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC;
  int raw = ::open(tmp.c_str(), flags, static_cast<mode_t>(mode));
  if (raw < 0 && errno == EEXIST) {
    ::unlink(tmp.c_str());  // our own pid's, left by a kill: a link is removed, never followed
    raw = ::open(tmp.c_str(), flags, static_cast<mode_t>(mode));
  }
  if (raw < 0) throw ConfigError(path + ": cannot write (" + Reason(errno) + ")");
  UniqueFd fd(raw);
  const auto fail = [&](const std::string& why) {
    ::close(fd.release());
    ::unlink(tmp.c_str());
    throw ConfigError(path + ": cannot write (" + why + ")");
  };
  // The mode exactly, not less the umask, and before the content (a key).
  if (::fchmod(fd.get(), static_cast<mode_t>(mode)) != 0) fail(Reason(errno));
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd.get(), content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(n < 0 ? Reason(errno) : "nothing written");
    done += static_cast<std::size_t>(n);
  }
  // fsync: a full disk or a quota is reported here on file systems that
  // delay allocation, rather than lost after a successful close.
  if (::fsync(fd.get()) != 0) fail(Reason(errno));
  if (::close(fd.release()) != 0) {
    const std::string why = Reason(errno);
    ::unlink(tmp.c_str());
    throw ConfigError(path + ": cannot write (" + why + ")");
  }
  // Checked again just before: what took the path meanwhile is not replaced.
  try {
    CheckReplaceable(path);
  } catch (const ConfigError&) {
    ::unlink(tmp.c_str());
    throw;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = Reason(errno);
    ::unlink(tmp.c_str());
    throw ConfigError(path + ": cannot write (" + why + ")");
  }
}

std::string WriteFailureReason(const std::string& path) {
  const int e = errno;
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  struct statvfs fs {};
  if (::statvfs(dir.c_str(), &fs) == 0 && fs.f_bavail == 0) return std::strerror(ENOSPC);
  if (e != 0) return std::strerror(e);
  return "write error";
}

}  // namespace fpr
