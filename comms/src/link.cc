#include "fpr/comms/link.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>

#include "fpr/common/config.h"
#include "fpr/common/files.h"

namespace fpr::comms {
namespace {

[[noreturn]] void Fail(std::string_view url, const std::string& what) {
  throw ConfigError("link '" + std::string(url) + "': " + what);
}

int ParsePort(std::string_view url, std::string_view text) {
  int port = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), port);
  if (ec != std::errc() || end != text.data() + text.size() || port < 1 || port > 65535) {
    Fail(url, "the port '" + std::string(text) + "' is not a number in [1, 65535]");
  }
  return port;
}

sockaddr_in Resolve(std::string_view url, const std::string& host, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (host.empty()) {
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    return a;
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) Fail(url, "cannot resolve the host '" + host + "': " + ::gai_strerror(rc));
  a.sin_addr = reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr;
  ::freeaddrinfo(found);
  return a;
}

std::string ToString(const sockaddr_in& a) {
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &a.sin_addr, text, sizeof text);
  return std::string(text) + ":" + std::to_string(ntohs(a.sin_port));
}

class UdpLink final : public Link {
 public:
  UdpLink(std::string url, const LinkUrl& u) : url_(std::move(url)) {
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) Fail(url_, std::string("socket: ") + std::strerror(errno));
    fd_ = fd;
    if (u.kind == LinkUrl::Kind::kUdpServer) {
      const int one = 1;
      ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
      const sockaddr_in local = Resolve(url_, u.host, u.port);
      if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
        const int e = errno;
        ::close(fd_);
        Fail(url_, "cannot listen on " + ToString(local) + ": " + std::strerror(e));
      }
    } else {
      peer_ = Resolve(url_, u.host, u.port);
      has_peer_ = true;
      fixed_peer_ = true;
    }
  }
  ~UdpLink() override { ::close(fd_); }

  std::size_t Read(std::span<std::uint8_t> buffer) override {
    for (;;) {
      sockaddr_in from{};
      socklen_t from_len = sizeof from;
      const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), 0, reinterpret_cast<sockaddr*>(&from), &from_len);
      if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
        if (errno == EINTR) continue;
        ++counters_.read_errors;  // ECONNREFUSED: our last datagram found no one; keep going
        return 0;
      }
      // Who sent it; it becomes the peer only when vouched for (Vouch): an
      // answer to whoever spoke last let any datagram, even random bytes,
      // take the autopilot's link.
      last_from_ = from;
      if (fixed_peer_ && !SameAddress(from, peer_)) {
        ++counters_.foreign_datagrams;  // udpout: only the peer it was given speaks
        continue;
      }
      counters_.bytes_in += n;
      return static_cast<std::size_t>(n);
    }
  }

  bool Write(std::span<const std::uint8_t> bytes) override {
    ++counters_.writes;
    if (!has_peer_) {
      ++counters_.writes_dropped;
      return false;
    }
    const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                               reinterpret_cast<const sockaddr*>(&peer_), sizeof peer_);
    if (n != static_cast<ssize_t>(bytes.size())) {
      ++counters_.writes_dropped;
      return false;
    }
    counters_.bytes_out += n;
    return true;
  }

  int fd() const override { return fd_; }
  bool has_peer() const override { return has_peer_; }
  std::string Describe() const override {
    return url_ + (has_peer_ ? " (peer " + ToString(peer_) + ")" : " (no peer yet)");
  }

  bool Admits(TimeNs now_ns, bool signed_link, TimeNs hold_ns) override {
    if (fixed_peer_ || signed_link || !has_peer_ || SameAddress(last_from_, peer_)) return true;
    if (now_ns - vouched_ns_ > hold_ns) return true;  // the peer fell silent: anyone may prove itself
    ++counters_.foreign_datagrams;
    return false;
  }
  bool LearnsPeer() const override { return !fixed_peer_; }

  std::optional<std::string> Vouch(TimeNs now_ns, bool authenticated, TimeNs hold_ns) override {
    if (fixed_peer_) return std::nullopt;
    if (has_peer_ && SameAddress(last_from_, peer_)) {
      vouched_ns_ = now_ns;
      return std::nullopt;
    }
    if (!has_peer_) {
      peer_ = last_from_;
      has_peer_ = true;
      vouched_ns_ = now_ns;
      ++counters_.peer_changes;
      return "autopilot link " + url_ + ": peer " + ToString(peer_) + " (its first valid" +
             (authenticated ? " signed" : "") + " frame)";
    }
    if (!authenticated && now_ns - vouched_ns_ <= hold_ns) return std::nullopt;
    const std::string old = ToString(peer_);
    const double silent_s = SecondsFromNs(now_ns - vouched_ns_);
    peer_ = last_from_;
    vouched_ns_ = now_ns;
    ++counters_.peer_changes;
    char why[96];
    if (authenticated) {
      std::snprintf(why, sizeof why, "a correctly signed frame from it");
    } else {
      std::snprintf(why, sizeof why, "a valid frame from it, the old peer silent for %.1f s", silent_s);
    }
    return "autopilot link " + url_ + ": peer moved from " + old + " to " + ToString(peer_) + " (" + why + ")";
  }

 private:
  static bool SameAddress(const sockaddr_in& a, const sockaddr_in& b) {
    return a.sin_addr.s_addr == b.sin_addr.s_addr && a.sin_port == b.sin_port;
  }
  std::string url_;
  bool fixed_peer_ = false;
  int fd_ = -1;
  sockaddr_in peer_{};
  sockaddr_in last_from_{};
  bool has_peer_ = false;
  TimeNs vouched_ns_ = 0;
};

speed_t BaudConstant(std::string_view url, int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 1500000:
      return B1500000;
    case 2000000:
      return B2000000;
    case 3000000:
      return B3000000;
    default:
      Fail(url, "the baud rate " + std::to_string(baud) +
                    " is not one of 9600 19200 38400 57600 115200 230400 460800 500000 921600 1000000 "
                    "1500000 2000000 3000000");
  }
}

class SerialLink final : public Link {
 public:
  SerialLink(std::string url, const LinkUrl& u) : url_(std::move(url)), device_(u.device) {
    const speed_t speed = BaudConstant(url_, u.baud);
    UniqueFd fd(::open(u.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
    if (fd.get() < 0) Fail(url_, "cannot open the device '" + u.device + "': " + std::strerror(errno));
    termios t{};
    if (::tcgetattr(fd.get(), &t) != 0) {
      Fail(url_, "'" + u.device + "' is not a serial line: " + std::strerror(errno));
    }
    // Raw bytes, 8N1, no flow control, no echo, no line discipline: MAVLink
    // frames hold every byte value.
    ::cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0 || ::tcsetattr(fd.get(), TCSANOW, &t) != 0) {
      Fail(url_,
           "cannot set " + std::to_string(u.baud) + " baud 8N1 raw on '" + u.device + "': " + std::strerror(errno));
    }
    ::tcflush(fd.get(), TCIOFLUSH);  // what the line held before we came is not ours
    fd_ = ::dup(fd.get());
    if (fd_ < 0) Fail(url_, std::string("dup: ") + std::strerror(errno));
    ::fcntl(fd_, F_SETFD, FD_CLOEXEC);
  }
  ~SerialLink() override { ::close(fd_); }

  std::size_t Read(std::span<std::uint8_t> buffer) override {
    for (;;) {
      const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno != EAGAIN && errno != EWOULDBLOCK) ++counters_.read_errors;
        return 0;
      }
      counters_.bytes_in += n;
      return static_cast<std::size_t>(n);
    }
  }

  bool Write(std::span<const std::uint8_t> bytes) override {
    ++counters_.writes;
    // All or nothing: half a frame on a UART would corrupt the next one too.
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n == static_cast<ssize_t>(bytes.size())) {
      counters_.bytes_out += n;
      return true;
    }
    ++counters_.writes_dropped;
    if (n > 0) counters_.bytes_out += n;  // a partial write: the receiver's CRC drops it
    return false;
  }

  int fd() const override { return fd_; }
  bool has_peer() const override { return true; }
  std::string Describe() const override { return url_; }

 private:
  std::string url_;
  std::string device_;
  int fd_ = -1;
};

}  // namespace

LinkUrl ParseLinkUrl(std::string_view url) {
  LinkUrl u;
  std::string_view rest;
  if (url.starts_with("udp://")) {
    u.kind = LinkUrl::Kind::kUdpServer;
    rest = url.substr(6);
  } else if (url.starts_with("udpout://")) {
    u.kind = LinkUrl::Kind::kUdpClient;
    rest = url.substr(9);
  } else if (url.starts_with("serial://")) {
    u.kind = LinkUrl::Kind::kSerial;
    rest = url.substr(9);
  } else {
    Fail(url, "expected udp://[HOST]:PORT, udpout://HOST:PORT or serial://DEVICE:BAUD");
  }
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string_view::npos) {
    Fail(url, u.kind == LinkUrl::Kind::kSerial ? "expected serial://DEVICE:BAUD (e.g. serial:///dev/ttyAMA0:921600)"
                                               : "expected a :PORT");
  }
  const std::string_view head = rest.substr(0, colon);
  const std::string_view tail = rest.substr(colon + 1);
  if (u.kind == LinkUrl::Kind::kSerial) {
    if (head.empty() || head[0] != '/') Fail(url, "the device must be an absolute path (serial:///dev/ttyAMA0:921600)");
    u.device = std::string(head);
    const auto [end, ec] = std::from_chars(tail.data(), tail.data() + tail.size(), u.baud);
    if (ec != std::errc() || end != tail.data() + tail.size() || u.baud <= 0) {
      Fail(url, "the baud rate '" + std::string(tail) + "' is not a positive number");
    }
    BaudConstant(url, u.baud);
    return u;
  }
  u.host = std::string(head);
  u.port = ParsePort(url, tail);
  if (u.kind == LinkUrl::Kind::kUdpClient && u.host.empty()) Fail(url, "udpout:// needs a host");
  return u;
}

std::unique_ptr<Link> OpenLink(std::string_view url) {
  const LinkUrl u = ParseLinkUrl(url);
  if (u.kind == LinkUrl::Kind::kSerial) return std::make_unique<SerialLink>(std::string(url), u);
  return std::make_unique<UdpLink>(std::string(url), u);
}

}  // namespace fpr::comms
