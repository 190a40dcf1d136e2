#include "fpr/comms/mavlink_signing.h"

#include <openssl/evp.h>
#include <openssl/rand.h>

#include <algorithm>
#include <memory>
#include <stdexcept>

namespace fpr::comms {

SigningKey NewSigningKey() {
  SigningKey k{};
  if (RAND_bytes(k.data(), static_cast<int>(k.size())) != 1) {
    throw std::runtime_error("MAVLink signing: OpenSSL's random generator failed");
  }
  return k;
}

std::uint64_t SigningTimestamp(std::int64_t unix_ns) {
  const std::int64_t since = unix_ns - kSigningEpochUnixS * 1'000'000'000LL;
  return since <= 0 ? 0 : static_cast<std::uint64_t>(since / 10'000);
}

std::array<std::uint8_t, 6> Signature(const SigningKey& key, std::span<const std::uint8_t> wire, std::uint8_t link_id,
                                      std::uint64_t timestamp) {
  std::array<std::uint8_t, 7> tail{link_id};
  for (int k = 0; k < 6; ++k) tail[static_cast<std::size_t>(1 + k)] = static_cast<std::uint8_t>(timestamp >> (8 * k));
  // libcrypto's SHA-256 through one digest context per thread, made once and
  // re-initialized per frame (not allocated per frame).
  static thread_local const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> context(EVP_MD_CTX_new(),
                                                                                            EVP_MD_CTX_free);
  EVP_MD_CTX* ctx = context.get();
  if (ctx == nullptr) throw std::runtime_error("MAVLink signing: OpenSSL cannot make a digest context");
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int n = 0;
  const bool ok =
      EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) == 1 && EVP_DigestUpdate(ctx, key.data(), key.size()) == 1 &&
      EVP_DigestUpdate(ctx, wire.data(), wire.size()) == 1 && EVP_DigestUpdate(ctx, tail.data(), tail.size()) == 1 &&
      EVP_DigestFinal_ex(ctx, digest.data(), &n) == 1;
  if (!ok || n < 6) throw std::runtime_error("MAVLink signing: SHA-256 failed");
  std::array<std::uint8_t, 6> s{};
  std::copy_n(digest.begin(), 6, s.begin());
  return s;
}

std::size_t EncodeSignedFrame(MavlinkFrame header, std::span<const std::uint8_t> payload, const SigningKey& key,
                              std::uint8_t link_id, std::uint64_t timestamp,
                              std::span<std::uint8_t, kMavlinkMaxFrame> out) {
  header.incompat_flags |= kIncompatSigned;  // before the CRC: it covers the flag
  const std::size_t n = EncodeFrame(header, payload, out);
  out[n] = link_id;
  for (int k = 0; k < 6; ++k)
    out[n + 1 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(timestamp >> (8 * k));
  const std::array<std::uint8_t, 6> s =
      Signature(key, std::span<const std::uint8_t>(out.data(), n), link_id, timestamp);
  std::copy(s.begin(), s.end(), out.begin() + static_cast<std::ptrdiff_t>(n + 7));
  return n + kMavlinkSignatureBytes;
}

const char* ToString(SignatureCheck c) {
  switch (c) {
    case SignatureCheck::kAccepted:
      return "accepted";
    case SignatureCheck::kUnsigned:
      return "unsigned";
    case SignatureCheck::kBadSignature:
      return "bad signature";
    case SignatureCheck::kReplayed:
      return "replayed";
    case SignatureCheck::kStale:
      return "stale";
  }
  return "?";
}

SignatureCheck SignatureVerifier::Check(const MavlinkFrame& f, std::uint64_t now) {
  if (!f.is_signed()) {
    ++counters_.unsigned_frames;
    return SignatureCheck::kUnsigned;
  }
  const std::uint8_t link_id = f.signature[0];
  std::uint64_t timestamp = 0;
  for (int k = 0; k < 6; ++k)
    timestamp |= static_cast<std::uint64_t>(f.signature[static_cast<std::size_t>(1 + k)]) << (8 * k);
  const std::array<std::uint8_t, 6> want =
      Signature(key_, std::span<const std::uint8_t>(f.wire.data(), f.wire_length), link_id, timestamp);
  if (!std::equal(want.begin(), want.end(), f.signature.begin() + 7)) {
    ++counters_.bad_signature;
    return SignatureCheck::kBadSignature;
  }
  if (timestamp + kMaxAge < now) {
    ++counters_.stale;
    return SignatureCheck::kStale;
  }
  Stream* free = nullptr;
  for (Stream& s : streams_) {
    if (s.used && s.sysid == f.sysid && s.compid == f.compid && s.link_id == link_id) {
      if (timestamp <= s.last) {
        ++counters_.replayed;
        return SignatureCheck::kReplayed;
      }
      s.last = timestamp;
      ++counters_.accepted;
      return SignatureCheck::kAccepted;
    }
    if (!s.used && free == nullptr) free = &s;
  }
  if (free == nullptr) {  // more streams than any link has: refused
    ++counters_.bad_signature;
    return SignatureCheck::kBadSignature;
  }
  *free = Stream{f.sysid, f.compid, link_id, timestamp, true};
  ++counters_.accepted;
  return SignatureCheck::kAccepted;
}

std::uint64_t FrameWriter::NextTimestamp(std::int64_t unix_ns) {
  last_timestamp_ = std::max(SigningTimestamp(unix_ns), last_timestamp_ + 1);
  return last_timestamp_;
}

}  // namespace fpr::comms
