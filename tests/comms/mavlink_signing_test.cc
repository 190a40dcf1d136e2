// MAVLink 2 signing against node-mavlink 2.3.0 (tests/comms/mavlink_peer.js
// `signed`, `verify`): its signed frame checked here, ours byte-identical to
// its and matched by it; then the receiver's rules (replay, age, key).
#include "fpr/comms/mavlink_signing.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <string>
#include <vector>

#include "fpr/comms/mavlink_messages.h"
#include "mavlink_peer.h"

namespace fpr::comms {
namespace {

using test::FromHex;
using test::Peer;
using test::ToHex;
constexpr auto Parse = test::ParseOne;

constexpr std::int64_t kUnixMs = 1765800000000;  // 2025-12-15 12:00 UTC

TEST(MavlinkSigning, AgreesWithNodeMavlinkAndAppliesTheReceiversRules) {
  const std::vector<std::string> theirs = Peer({"signed", std::to_string(kUnixMs)});
  ASSERT_EQ(theirs.size(), 2u);
  const std::vector<std::uint8_t> key_bytes = FromHex(theirs[0]);
  ASSERT_EQ(key_bytes.size(), 32u);
  SigningKey key{};
  std::copy(key_bytes.begin(), key_bytes.end(), key.begin());
  const std::uint64_t t = SigningTimestamp(kUnixMs * 1'000'000);
  EXPECT_EQ(t, static_cast<std::uint64_t>(kUnixMs - 1420070400000LL) * 100);

  // Theirs, checked here.
  const std::vector<std::uint8_t> signed_frame = FromHex(theirs[1]);
  const MavlinkFrame f = Parse(signed_frame);
  ASSERT_TRUE(f.is_signed());
  SignatureVerifier v(key);
  EXPECT_EQ(v.Check(f, t), SignatureCheck::kAccepted);
  EXPECT_EQ(v.Check(f, t), SignatureCheck::kReplayed);  // the same timestamp again
  SigningKey wrong = key;
  wrong[0] ^= 1;
  EXPECT_EQ(SignatureVerifier(wrong).Check(f, t), SignatureCheck::kBadSignature);
  EXPECT_EQ(SignatureVerifier(key).Check(f, t + SignatureVerifier::kMaxAge + 1), SignatureCheck::kStale);
  MavlinkFrame tampered = f;
  tampered.wire[12] ^= 0x10;  // a payload bit, CRC untouched: only the signature can tell
  EXPECT_EQ(SignatureVerifier(key).Check(tampered, t), SignatureCheck::kBadSignature);

  // Ours: the same HEARTBEAT (mavlink_peer.js messages()[0]), link 3, same time.
  MavlinkFrame h;
  h.sysid = 1, h.compid = 1, h.seq = 5, h.msgid = 0;
  const std::vector<std::uint8_t> hb = {0, 0, 6, 0, 2, 12, 0x81, 4, 3};
  std::array<std::uint8_t, kMavlinkMaxFrame> out{};
  std::size_t n = EncodeSignedFrame(h, hb, key, 3, t, out);
  EXPECT_EQ(ToHex(std::span<const std::uint8_t>(out.data(), n)), theirs[1]);
  // A later one of ours: node-mavlink finds its signature right, and so do
  // we; an unsigned frame is told apart.
  h.seq = 6;
  n = EncodeSignedFrame(h, hb, key, 3, t + 1, out);
  const std::vector<std::string> verdict = Peer({"verify", ToHex(std::span<const std::uint8_t>(out.data(), n))});
  ASSERT_EQ(verdict.size(), 1u);
  EXPECT_EQ(verdict[0], "match");
  EXPECT_EQ(v.Check(Parse(std::span<const std::uint8_t>(out.data(), n)), t + 1), SignatureCheck::kAccepted);
  n = EncodeFrame(h, hb, out);
  EXPECT_EQ(v.Check(Parse(std::span<const std::uint8_t>(out.data(), n)), t + 2), SignatureCheck::kUnsigned);
  EXPECT_EQ(v.counters().accepted, 2);
  EXPECT_EQ(v.counters().replayed, 1);
  EXPECT_EQ(v.counters().unsigned_frames, 1);
}

TEST(FrameWriter, NumbersItsFramesAndNeverRepeatsASigningTimestamp) {
  SigningKey key{};
  key.fill(3);
  FrameWriter writer(7, 191, key, 2);
  std::vector<MavlinkFrame> got;
  MavlinkParser parser([&](const MavlinkFrame& f) { got.push_back(f); });
  Heartbeat h;
  const std::int64_t unix_ns = 1'700'000'000'000'000'000;
  for (int k = 0; k < 5; ++k) parser.Feed(writer.Encode(h, unix_ns));  // five frames within one 10 us tick
  ASSERT_EQ(got.size(), 5u);
  SignatureVerifier verifier(key);
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].seq, k);
    EXPECT_EQ(got[k].sysid, 7);
    EXPECT_EQ(got[k].compid, 191);
    EXPECT_TRUE(got[k].is_signed());
    EXPECT_EQ(got[k].signature[0], 2) << "the link id";
    // Each accepted: the receiver's replay rule sees strictly increasing stamps.
    EXPECT_EQ(verifier.Check(got[k], SigningTimestamp(unix_ns)), SignatureCheck::kAccepted) << k;
  }
  // Without a key: plain MAVLink 2 frames.
  FrameWriter plain(1, 1);
  got.clear();
  parser.Feed(plain.Encode(h, 0));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_FALSE(got[0].is_signed());
}

}  // namespace
}  // namespace fpr::comms
