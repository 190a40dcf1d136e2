// MAVLink 2 message signing (the developer guide's "Message signing"): a
// 13-byte block after the CRC, link_id (u8), timestamp (u48, 10 us units
// since 2015-01-01 00:00 UTC) and the first 6 bytes of
// SHA-256(key[32] + header + payload + CRC + link_id + timestamp), the
// header's incompat flag 0x01 set before the CRC. SHA-256 is OpenSSL's
// libcrypto. A receiver accepts a frame only with the right signature, a
// timestamp newer than the last it accepted for the same (sysid, compid,
// link_id) and not more than a minute behind its own clock.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "fpr/comms/mavlink_frame.h"

namespace fpr::comms {

using SigningKey = std::array<std::uint8_t, 32>;

// A new secret key from OpenSSL's CSPRNG (fpr-keys mavlink-key).
SigningKey NewSigningKey();

// The signing clock: 10 us units since 2015-01-01 00:00:00 UTC.
inline constexpr std::int64_t kSigningEpochUnixS = 1420070400;
std::uint64_t SigningTimestamp(std::int64_t unix_ns);

// The 6-byte signature of a frame's wire bytes (header, payload, CRC).
std::array<std::uint8_t, 6> Signature(const SigningKey& key, std::span<const std::uint8_t> wire, std::uint8_t link_id,
                                      std::uint64_t timestamp);

// EncodeFrame with the signed flag and the signature block; returns the length.
std::size_t EncodeSignedFrame(MavlinkFrame header, std::span<const std::uint8_t> payload, const SigningKey& key,
                              std::uint8_t link_id, std::uint64_t timestamp,
                              std::span<std::uint8_t, kMavlinkMaxFrame> out);

enum class SignatureCheck { kAccepted, kUnsigned, kBadSignature, kReplayed, kStale };
const char* ToString(SignatureCheck c);

struct SigningCounters {
  long accepted = 0, unsigned_frames = 0, bad_signature = 0, replayed = 0, stale = 0;
};

// The receiver's rules, with the last accepted timestamp per stream (up to
// kStreams streams: a link has a handful; more are refused, counted as bad).
// No allocation.
class SignatureVerifier {
 public:
  static constexpr std::size_t kStreams = 32;
  static constexpr std::uint64_t kMaxAge = 6'000'000;  // one minute, in 10 us units
  explicit SignatureVerifier(const SigningKey& key) : key_(key) {}
  // `now` is the local signing clock (SigningTimestamp of the local time).
  SignatureCheck Check(const MavlinkFrame& frame, std::uint64_t now);
  const SigningCounters& counters() const { return counters_; }

 private:
  struct Stream {
    std::uint8_t sysid = 0, compid = 0, link_id = 0;
    std::uint64_t last = 0;
    bool used = false;
  };
  SigningKey key_;
  std::array<Stream, kStreams> streams_{};
  SigningCounters counters_;
};

// The frames of one sender (system and component), numbered in turn and,
// with a key, signed on a signing clock that never repeats a timestamp,
// even for several frames within one 10 us tick (the receiver's replay
// rule). The flight program's PX4 client and SITL's simulated PX4 both send
// through one.
class FrameWriter {
 public:
  FrameWriter(std::uint8_t sysid, std::uint8_t compid, std::optional<SigningKey> key = std::nullopt,
              std::uint8_t link_id = 0)
      : sysid_(sysid), compid_(compid), key_(key), link_id_(link_id) {}
  // `m`'s frame, in this writer's buffer until the next call; unix_ns: the
  // signing clock's time (Unix).
  template <typename Message>
  std::span<const std::uint8_t> Encode(const Message& m, std::int64_t unix_ns) {
    std::array<std::uint8_t, Message::kLength> payload{};
    m.Pack(payload.data());
    MavlinkFrame header;
    header.seq = seq_++;
    header.sysid = sysid_;
    header.compid = compid_;
    header.msgid = Message::kId;
    const std::size_t n = key_ ? EncodeSignedFrame(header, payload, *key_, link_id_, NextTimestamp(unix_ns), out_)
                               : EncodeFrame(header, payload, out_);
    return {out_.data(), n};
  }
  // Signs from the next frame on with `key` (SETUP_SIGNING's).
  void SetKey(const SigningKey& key) { key_ = key; }

 private:
  std::uint64_t NextTimestamp(std::int64_t unix_ns);
  std::uint8_t sysid_, compid_;
  std::optional<SigningKey> key_;
  std::uint8_t link_id_;
  std::uint8_t seq_ = 0;
  std::uint64_t last_timestamp_ = 0;
  std::array<std::uint8_t, kMavlinkMaxFrame> out_{};
};

}  // namespace fpr::comms
