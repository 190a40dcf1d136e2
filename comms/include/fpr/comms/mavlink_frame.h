// MAVLink 2 framing: the 10-byte header, the payload truncated of its
// trailing zeros by the sender and zero-filled by the receiver, CRC-16/
// MCRF4XX over header and payload with the message's CRC_EXTRA, and the
// optional 13-byte signature block (its checking is the signing layer's).
// Facts: the MAVLink developer guide (serialization) and message_definitions
// v1.0 (ids, CRC_EXTRA, lengths: the table in mavlink_frame.cc).
//
// Why our own: Debian packages no MAVLink library, and the generated C
// headers (pymavlink's mavgen) would be a build-time Python step for the
// dozen messages the flight program needs. This is table-driven and small;
// tests check it against node-mavlink, an independent implementation.
//
// No allocation: a parser keeps one frame's bytes in a fixed buffer.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>

namespace fpr::comms {

inline constexpr std::uint8_t kMavlink2Magic = 0xFD;
inline constexpr std::size_t kMavlinkHeaderBytes = 10;
inline constexpr std::size_t kMavlinkSignatureBytes = 13;
inline constexpr std::size_t kMavlinkMaxPayload = 255;
inline constexpr std::size_t kMavlinkMaxFrame = kMavlinkHeaderBytes + kMavlinkMaxPayload + 2 + kMavlinkSignatureBytes;
inline constexpr std::uint8_t kIncompatSigned = 0x01;

// CRC-16/MCRF4XX (X.25 polynomial 0x1021 reflected, initial 0xFFFF), the
// running form MAVLink uses: `crc` is the value so far.
std::uint16_t CrcAccumulate(std::uint8_t byte, std::uint16_t crc);
std::uint16_t Crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF);

// What a receiver must know of a message id to check and size it.
struct MessageInfo {
  std::uint32_t id;
  std::uint8_t crc_extra;
  std::uint8_t min_length;  // the base fields (MAVLink 1's length)
  std::uint8_t max_length;  // with the extension fields
  const char* name;
};
// The messages of the flight program; nullptr for another id.
const MessageInfo* FindMessage(std::uint32_t id);

struct MavlinkFrame {
  std::uint8_t incompat_flags = 0;
  std::uint8_t compat_flags = 0;
  std::uint8_t seq = 0;
  std::uint8_t sysid = 0;
  std::uint8_t compid = 0;
  std::uint32_t msgid = 0;
  // Zero-filled to the message's max_length on receipt; `length` is what
  // was on the wire (possibly truncated).
  std::array<std::uint8_t, kMavlinkMaxPayload> payload{};
  std::uint8_t length = 0;
  bool is_signed() const { return (incompat_flags & kIncompatSigned) != 0; }
  // The signature block as received (link_id, timestamp u48 LE, 6 bytes).
  std::array<std::uint8_t, kMavlinkSignatureBytes> signature{};
  // Header + payload + CRC as on the wire, for the signature's hash.
  std::array<std::uint8_t, kMavlinkMaxFrame> wire{};
  std::size_t wire_length = 0;  // without the signature block
};

// Writes the frame (header, payload truncated of trailing zeros except the
// first byte, CRC) into `out`; returns its length. The signature block is
// not written (the signing layer appends it and sets the flag first).
// Throws std::invalid_argument for an unknown id or a payload longer than
// the message's max_length.
std::size_t EncodeFrame(const MavlinkFrame& frame, std::span<const std::uint8_t> payload,
                        std::span<std::uint8_t, kMavlinkMaxFrame> out);

struct ParserCounters {
  long frames = 0;         // delivered
  long bad_crc = 0;        // CRC (with CRC_EXTRA) did not match
  long unknown_id = 0;     // not in the table: skipped (its CRC cannot be checked)
  long bad_length = 0;     // longer than the message's max_length
  long garbage_bytes = 0;  // bytes outside any frame (MAVLink 1 frames included)
  long incompatible = 0;   // incompat flags other than signing: cannot be parsed
};

// A byte-stream parser: feed it what the link reads, in any pieces; each
// complete, checked frame goes to the callback. A bad frame costs only its
// first byte: the search for the next magic byte restarts right after it.
class MavlinkParser {
 public:
  using Callback = std::function<void(const MavlinkFrame&)>;
  explicit MavlinkParser(Callback on_frame) : on_frame_(std::move(on_frame)) {}
  void Feed(std::span<const std::uint8_t> bytes);
  // Forgets a frame begun and not finished (counted as garbage): a datagram
  // link holds whole frames, so what one datagram left unfinished is never
  // finished by another sender's next one.
  void EndOfDatagram();
  const ParserCounters& counters() const { return counters_; }

 private:
  // Tries to take a frame from the front of buffer_; false when more bytes
  // are needed.
  bool TakeFrame();
  void Drop(std::size_t n);

  Callback on_frame_;
  std::array<std::uint8_t, 2 * kMavlinkMaxFrame> buffer_{};
  std::size_t size_ = 0;
  MavlinkFrame frame_;
  ParserCounters counters_;
};

}  // namespace fpr::comms
