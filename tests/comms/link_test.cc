// The links by URL: parsing with errors that name the URL, a UDP server and
// client on loopback, and a serial line played by a pseudo-terminal (the
// kernel's tty layer, with termios, as a UART has it), garbage included.
#include "fpr/comms/link.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <pty.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <thread>
#include <vector>

#include "fpr/common/config.h"
#include "fpr/comms/mavlink_messages.h"

namespace fpr::comms {
namespace {

std::string ErrorOf(const std::string& url) {
  try {
    OpenLink(url);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(LinkUrl, ParsesTheThreeKinds) {
  LinkUrl u = ParseLinkUrl("udp://:14540");
  EXPECT_EQ(u.kind, LinkUrl::Kind::kUdpServer);
  EXPECT_EQ(u.host, "");
  EXPECT_EQ(u.port, 14540);
  u = ParseLinkUrl("udpout://127.0.0.1:14580");
  EXPECT_EQ(u.kind, LinkUrl::Kind::kUdpClient);
  EXPECT_EQ(u.host, "127.0.0.1");
  EXPECT_EQ(u.port, 14580);
  u = ParseLinkUrl("serial:///dev/ttyAMA0:921600");
  EXPECT_EQ(u.kind, LinkUrl::Kind::kSerial);
  EXPECT_EQ(u.device, "/dev/ttyAMA0");
  EXPECT_EQ(u.baud, 921600);
}

TEST(LinkUrl, BadUrlsAreRefusedNamingTheUrlAndTheFault) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"tcp://:5760", "expected udp://"},
      {"udp://14540", "expected a :PORT"},
      {"udp://:0", "not a number in [1, 65535]"},
      {"udp://:70000", "not a number in [1, 65535]"},
      {"udp://:14540x", "not a number"},
      {"udpout://:14540", "needs a host"},
      {"serial://ttyAMA0:921600", "absolute path"},
      {"serial:///dev/ttyAMA0", "serial://DEVICE:BAUD"},
      {"serial:///dev/ttyAMA0:12345", "baud rate 12345 is not one of"},
      {"serial:///dev/ttyAMA0:fast", "is not a positive number"},
      {"serial:///nonexistent/tty:115200", "cannot open the device '/nonexistent/tty'"},
      {"udpout://no-such-host.invalid:14540", "cannot resolve the host"},
  };
  for (const auto& [url, what] : cases) {
    const std::string e = ErrorOf(url);
    EXPECT_NE(e.find("'" + url + "'"), std::string::npos) << url << ": " << e;
    EXPECT_NE(e.find(what), std::string::npos) << url << ": " << e;
  }
  // A file that is not a tty.
  const std::string file = testing::TempDir() + "not_a_tty";
  {
    FILE* f = std::fopen(file.c_str(), "w");
    std::fclose(f);
  }
  EXPECT_NE(ErrorOf("serial://" + file + ":115200").find("is not a serial line"), std::string::npos);
}

int FreeUdpPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

// Reads until something comes or 2 s pass (the kernel delivers loopback
// datagrams at once; the bound only keeps a broken test from hanging).
std::vector<std::uint8_t> ReadSome(Link& link) {
  std::array<std::uint8_t, 2048> buffer{};
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (std::chrono::steady_clock::now() < until) {
    const std::size_t n = link.Read(buffer);
    if (n > 0) return {buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n)};
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return {};
}

// A udp:// server answers only a sender vouched for (Vouch: the protocol
// above saw a valid frame of it), never merely whoever sent last.
TEST(UdpLink, ServerAnswersOnlyASenderVouchedFor) {
  const int port = FreeUdpPort();
  auto server = OpenLink("udp://127.0.0.1:" + std::to_string(port));
  auto client = OpenLink("udpout://127.0.0.1:" + std::to_string(port));
  std::array<std::uint8_t, 64> buffer{};
  EXPECT_EQ(server->Read(buffer), 0u) << "nothing waits: Read returns at once";
  EXPECT_FALSE(server->has_peer());
  const std::vector<std::uint8_t> hello = {1, 2, 3};
  EXPECT_FALSE(server->Write(hello)) << "no peer yet";
  EXPECT_EQ(server->counters().writes_dropped, 1);
  ASSERT_TRUE(client->Write(hello));
  EXPECT_EQ(ReadSome(*server), hello);
  EXPECT_FALSE(server->has_peer()) << "a datagram alone is no evidence";
  EXPECT_TRUE(server->Admits(1, false, 1'500'000'000)) << "no peer yet: anyone may prove itself";
  const std::optional<std::string> line = server->Vouch(1, false, 1'500'000'000);
  ASSERT_TRUE(line.has_value());
  EXPECT_NE(line->find("peer 127.0.0.1:"), std::string::npos) << *line;
  EXPECT_TRUE(server->has_peer());
  // Another sender: not the peer; unsigned, it does not move a live peer,
  // a signed frame of it does (and says so), and so does one after the
  // peer's silence.
  auto other = OpenLink("udpout://127.0.0.1:" + std::to_string(port));
  ASSERT_TRUE(other->Write(hello));
  EXPECT_EQ(ReadSome(*server), hello);
  // Unsigned, a stranger beside a live peer is not even parsed (and is
  // counted); a signed link parses it (its signature decides), and so does
  // an unsigned one once the peer has been silent for the hold.
  EXPECT_FALSE(server->Admits(2, false, 1'500'000'000));
  EXPECT_EQ(server->counters().foreign_datagrams, 1);
  EXPECT_TRUE(server->Admits(2, true, 1'500'000'000));
  EXPECT_TRUE(server->Admits(2'000'000'000, false, 1'500'000'000));
  EXPECT_EQ(server->counters().foreign_datagrams, 1);
  EXPECT_FALSE(server->Vouch(2, false, 1'500'000'000).has_value());
  EXPECT_EQ(server->counters().peer_changes, 1);
  const std::optional<std::string> moved = server->Vouch(2'000'000'000, false, 1'500'000'000);
  ASSERT_TRUE(moved.has_value());
  EXPECT_NE(moved->find("silent for 2.0 s"), std::string::npos) << *moved;
  EXPECT_EQ(server->counters().peer_changes, 2);
  ASSERT_TRUE(client->Write(hello));
  EXPECT_EQ(ReadSome(*server), hello);
  const std::optional<std::string> back_signed = server->Vouch(2'000'000'001, true, 1'500'000'000);
  ASSERT_TRUE(back_signed.has_value());
  EXPECT_NE(back_signed->find("a correctly signed frame"), std::string::npos) << *back_signed;
  const std::vector<std::uint8_t> back = {9, 8, 7, 6};
  ASSERT_TRUE(server->Write(back));
  EXPECT_EQ(ReadSome(*client), back);
  EXPECT_EQ(server->counters().bytes_in, 9);
  EXPECT_EQ(server->counters().bytes_out, 4);
  EXPECT_NE(server->Describe().find("peer 127.0.0.1:"), std::string::npos) << server->Describe();
}

TEST(UdpLink, APortInUseIsNamed) {
  const int port = FreeUdpPort();
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const std::string e = ErrorOf("udp://127.0.0.1:" + std::to_string(port));
  ::close(fd);
  EXPECT_NE(e.find("cannot listen on 127.0.0.1:" + std::to_string(port)), std::string::npos) << e;
}

TEST(SerialLink, FramesThroughAPseudoTerminalWithGarbageBetween) {
  int master = -1, slave = -1;
  char name[256] = {};
  ASSERT_EQ(::openpty(&master, &slave, name, nullptr, nullptr), 0);
  auto link = OpenLink(std::string("serial://") + name + ":921600");
  ::fcntl(master, F_SETFL, O_NONBLOCK);

  // Two heartbeats with line noise around them, as a UART gives after a
  // reconnect: the parser must find both and count the rest.
  std::array<std::uint8_t, kMavlinkMaxFrame> frame{};
  Heartbeat h;
  h.type = 2;
  h.autopilot = 12;
  MavlinkFrame header;
  header.sysid = 1;
  header.compid = 1;
  const std::size_t n = EncodeMessage(h, header, frame);
  std::vector<std::uint8_t> wire = {0x00, 0xFD, 0x13, 0x55, 0xAA};
  wire.insert(wire.end(), frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(n));
  wire.insert(wire.end(), {0xFE, 0x09, 0x00});  // a MAVLink 1 start, cut
  wire.insert(wire.end(), frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(n));
  ASSERT_EQ(::write(master, wire.data(), wire.size()), static_cast<ssize_t>(wire.size()));

  int frames = 0;
  MavlinkParser parser([&](const MavlinkFrame& f) { frames += f.msgid == Heartbeat::kId ? 1 : 0; });
  std::size_t total = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  std::array<std::uint8_t, 512> buffer{};
  while (total < wire.size() && std::chrono::steady_clock::now() < until) {
    const std::size_t got = link->Read(buffer);
    parser.Feed(std::span<const std::uint8_t>(buffer.data(), got));
    total += got;
    if (got == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(total, wire.size()) << "raw mode: every byte through, none translated";
  EXPECT_EQ(frames, 2);
  // The 8 bytes outside the frames: the 0xFD with incompatible flags (0x55)
  // is one refused frame start, the other 7 are garbage.
  EXPECT_EQ(parser.counters().incompatible, 1);
  EXPECT_EQ(parser.counters().garbage_bytes, 7);

  // And the other way: what the link writes comes out whole.
  ASSERT_TRUE(link->Write(std::span<const std::uint8_t>(frame.data(), n)));
  std::vector<std::uint8_t> out;
  const auto until2 = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (out.size() < n && std::chrono::steady_clock::now() < until2) {
    const ssize_t got = ::read(master, buffer.data(), buffer.size());
    if (got > 0)
      out.insert(out.end(), buffer.begin(), buffer.begin() + got);
    else
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(out, std::vector<std::uint8_t>(frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(n)));
  ::close(slave);
  ::close(master);
}

}  // namespace
}  // namespace fpr::comms
