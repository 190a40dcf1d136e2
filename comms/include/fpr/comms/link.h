// The byte links to an autopilot, opened from a MAVSDK-style connection URL:
//   udp://[HOST]:PORT        listen on PORT (HOST: the address to bind, all
//                            when empty) and answer the peer vouched for
//                            (Vouch): the sender of a valid frame of the
//                            autopilot, never merely whoever sent last; this
//                            is how a companion computer meets PX4 SITL
//                            (udp://:14540) or a telemetry bridge;
//   udpout://HOST:PORT       send to HOST:PORT from an ephemeral port, and
//                            take what comes back;
//   serial://DEVICE:BAUD     a UART (serial:///dev/ttyAMA0:921600 on a
//                            Raspberry Pi), raw 8N1, no flow control.
// Every link is non-blocking: Read returns what is waiting (nothing when
// nothing is), and Write never waits: what the kernel cannot take now is
// dropped and counted, since a setpoint that waits is worse than one lost
// (the next one follows in 20 ms). The control loop polls fd() for input.
//
// This is operating-system I/O; the protocol state machines above it take
// bytes and time as arguments.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "fpr/common/time.h"

namespace fpr::comms {

struct LinkCounters {
  long bytes_in = 0;
  long bytes_out = 0;
  long writes = 0;
  long writes_dropped = 0;  // the kernel's buffer was full, or no peer known yet
  long read_errors = 0;     // e.g. ICMP port unreachable on UDP, a UART framing error
  // From another sender than the peer, dropped unread: udpout:// (only its
  // peer speaks) and an unsigned udp:// link whose peer is alive (Admits).
  long foreign_datagrams = 0;
  long peer_changes = 0;  // udp://: the peer set or moved (each logged by its caller)
};

class Link {
 public:
  virtual ~Link() = default;
  // Copies what is waiting into `buffer` (one datagram on UDP); 0 when nothing is.
  virtual std::size_t Read(std::span<std::uint8_t> buffer) = 0;
  // Sends `bytes` whole or not at all (counted as dropped). Returns whether sent.
  virtual bool Write(std::span<const std::uint8_t> bytes) = 0;
  // For poll(2): readable when Read would return bytes.
  virtual int fd() const = 0;
  // Whether Write has somewhere to send (a udp:// link learns its peer from
  // the first datagram it receives).
  virtual bool has_peer() const = 0;
  // The URL it was opened from, and what it is connected to now.
  virtual std::string Describe() const = 0;

  // A link that learns its peer (udp://) sends only to a sender vouched for.
  // Read returns every datagram, from anyone; the protocol above decides
  // whether the one just read was evidence (a frame that passed the CRC, the
  // signature when there is a key, and came from the configured system) and
  // says so here. The peer is the first sender vouched for; it moves to
  // another sender on an authenticated (signed) frame at once, on an
  // unsigned one only when the peer has not been vouched for in `hold_ns`
  // (an unsigned link has no proof, so a live autopilot is never displaced
  // by a stranger's forged heartbeat). Returns a line to log when the peer
  // was set or moved. Links with a fixed peer ignore it.
  virtual std::optional<std::string> Vouch(TimeNs /*now_ns*/, bool /*authenticated*/, TimeNs /*hold_ns*/) {
    return std::nullopt;
  }
  // Whether the datagram just read may be parsed at all. Without a key there
  // is no telling a forged heartbeat from PX4's, so an unsigned link that
  // learns its peer does not even parse another sender's datagrams while its
  // peer has been vouched for within `hold_ns`; those are counted as
  // foreign. Everything else is admitted (and proves itself, or not, above).
  virtual bool Admits(TimeNs /*now_ns*/, bool /*signed_link*/, TimeNs /*hold_ns*/) { return true; }
  // Whether it learns its peer (udp://) rather than having one (udpout://,
  // serial://): then each Read is one datagram, parsed on its own.
  virtual bool LearnsPeer() const { return false; }
  const LinkCounters& counters() const { return counters_; }

 protected:
  LinkCounters counters_;
};

// What a URL says, checked.
struct LinkUrl {
  enum class Kind { kUdpServer, kUdpClient, kSerial } kind = Kind::kUdpServer;
  std::string host;  // udp: the address to bind (empty: any); udpout: the peer
  int port = 0;
  std::string device;  // serial
  int baud = 0;
};
// Throws ConfigError naming the URL and what is wrong with it.
LinkUrl ParseLinkUrl(std::string_view url);

// Opens the link. Throws ConfigError naming the URL (a port in use, a device
// that does not open, a baud rate the line does not support).
std::unique_ptr<Link> OpenLink(std::string_view url);

}  // namespace fpr::comms
