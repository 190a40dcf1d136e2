// MAVLink 2 framing. Independent references here: CRC-16/MCRF4XX's
// published check value, and CRC_EXTRA derived from the messages' XML
// definitions the way mavgen does (name, then each base field's type and
// name in wire order, array lengths as a byte), and node-mavlink 2.3.0 (npm,
// deps/npm) run as the other end: its frames parsed here, ours by it.
#include "fpr/comms/mavlink_frame.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "mavlink_peer.h"

namespace fpr::comms {
namespace {

std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// mavgen's CRC_EXTRA: over "NAME " and "type name " per base field in wire
// order (and the array length as one byte), folded to 8 bits.
std::uint8_t CrcExtra(const std::string& name, const std::vector<std::pair<std::string, int>>& fields) {
  std::uint16_t crc = Crc16(Bytes(name + " "));
  for (const auto& [type_and_name, array] : fields) {
    crc = Crc16(Bytes(type_and_name + " "), crc);
    if (array > 0) crc = CrcAccumulate(static_cast<std::uint8_t>(array), crc);
  }
  return static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

TEST(MavlinkFrame, CrcIsMcrf4xxAndCrcExtraFollowsTheDefinitions) {
  EXPECT_EQ(Crc16(Bytes("123456789")), 0x6F91);
  // minimal.xml: HEARTBEAT (custom_mode first: wire order sorts by size).
  EXPECT_EQ(CrcExtra("HEARTBEAT", {{"uint32_t custom_mode", 0},
                                   {"uint8_t type", 0},
                                   {"uint8_t autopilot", 0},
                                   {"uint8_t base_mode", 0},
                                   {"uint8_t system_status", 0},
                                   {"uint8_t mavlink_version", 0}}),
            FindMessage(0)->crc_extra);
  // common.xml: SET_ATTITUDE_TARGET, base fields only (thrust_body is an extension).
  EXPECT_EQ(CrcExtra("SET_ATTITUDE_TARGET", {{"uint32_t time_boot_ms", 0},
                                             {"float q", 4},
                                             {"float body_roll_rate", 0},
                                             {"float body_pitch_rate", 0},
                                             {"float body_yaw_rate", 0},
                                             {"float thrust", 0},
                                             {"uint8_t target_system", 0},
                                             {"uint8_t target_component", 0},
                                             {"uint8_t type_mask", 0}}),
            FindMessage(82)->crc_extra);
  EXPECT_EQ(CrcExtra("TIMESYNC", {{"int64_t tc1", 0}, {"int64_t ts1", 0}}), FindMessage(111)->crc_extra);
  EXPECT_EQ(FindMessage(12345), nullptr);
}

struct Collected {
  std::vector<MavlinkFrame> frames;
  MavlinkParser parser{[this](const MavlinkFrame& f) { frames.push_back(f); }};
};

std::vector<std::uint8_t> Encode(std::uint32_t msgid, std::vector<std::uint8_t> payload, std::uint8_t seq = 7) {
  MavlinkFrame f;
  f.seq = seq;
  f.sysid = 1;
  f.compid = 191;
  f.msgid = msgid;
  std::array<std::uint8_t, kMavlinkMaxFrame> out{};
  const std::size_t n = EncodeFrame(f, payload, out);
  return {out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n)};
}

TEST(MavlinkFrame, TrailingZerosAreCutOnTheWireAndRestoredOnReceipt) {
  std::vector<std::uint8_t> p(39, 0);  // SET_ATTITUDE_TARGET's base length
  p[4] = 0x80;                         // q[0]'s first byte
  p[38] = 0;                           // type_mask 0: the tail is zeros
  const std::vector<std::uint8_t> wire = Encode(82, p);
  EXPECT_EQ(wire[1], 5);  // the payload up to its last non-zero byte
  EXPECT_EQ(wire.size(), 10u + 5 + 2);
  Collected c;
  c.parser.Feed(wire);
  ASSERT_EQ(c.frames.size(), 1u);
  const MavlinkFrame& f = c.frames[0];
  EXPECT_EQ(f.msgid, 82u);
  EXPECT_EQ(f.seq, 7);
  EXPECT_EQ(f.sysid, 1);
  EXPECT_EQ(f.compid, 191);
  EXPECT_EQ(f.length, 5);
  for (std::size_t k = 0; k < 51; ++k) EXPECT_EQ(f.payload[k], k < p.size() ? p[k] : 0) << k;
  // An all-zero payload keeps its first byte (node-mavlink sends none: accepted too).
  EXPECT_EQ(Encode(0, std::vector<std::uint8_t>(9, 0))[1], 1);
}

TEST(MavlinkFrame, GarbageBadCrcAndUnknownIdsCostOnlyThemselves) {
  const std::vector<std::uint8_t> hb = Encode(0, {1, 2, 3, 4, 5, 6, 7, 8, 3});
  std::vector<std::uint8_t> bad_frame = hb;
  bad_frame[12] ^= 0x40;  // a payload bit flipped
  // An unknown message: framed like any other, its CRC uncheckable.
  const std::vector<std::uint8_t> unknown = {0xFD, 3, 0, 0, 9, 1, 1, 0x39, 0x30, 0, 1, 2, 3, 0xAA, 0xBB};
  std::vector<std::uint8_t> stream = {0x00, 0xFE, 0x55};  // garbage, a MAVLink 1 magic among it
  for (const std::vector<std::uint8_t>* part :
       {&hb, static_cast<const std::vector<std::uint8_t>*>(&bad_frame), &unknown, &hb})
    stream.insert(stream.end(), part->begin(), part->end());
  // Fed byte by byte, as a serial line delivers it.
  Collected c;
  for (std::uint8_t b : stream) c.parser.Feed(std::span<const std::uint8_t>(&b, 1));
  ASSERT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(c.frames[1].payload[8], 3);
  EXPECT_EQ(c.parser.counters().bad_crc, 1);
  EXPECT_EQ(c.parser.counters().unknown_id, 1);
  // The garbage, and the bad frame's bytes after its magic once the search resumed.
  EXPECT_EQ(c.parser.counters().garbage_bytes, 3 + static_cast<long>(bad_frame.size()) - 1);
}

TEST(MavlinkFrame, ASignedFrameCarriesItsSignatureBlockAndOtherFlagsAreRefused) {
  MavlinkFrame f;
  f.incompat_flags = kIncompatSigned;
  f.msgid = 0;
  std::array<std::uint8_t, kMavlinkMaxFrame> out{};
  const std::vector<std::uint8_t> payload = {1, 0, 0, 0, 2, 3, 4, 5, 3};
  const std::size_t n = EncodeFrame(f, payload, out);
  std::vector<std::uint8_t> wire(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
  for (int k = 0; k < 13; ++k) wire.push_back(static_cast<std::uint8_t>(100 + k));
  Collected c;
  c.parser.Feed(wire);
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_TRUE(c.frames[0].is_signed());
  EXPECT_EQ(c.frames[0].signature[0], 100);
  EXPECT_EQ(c.frames[0].signature[12], 112);
  EXPECT_EQ(c.frames[0].wire_length, n);
  std::vector<std::uint8_t> odd(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
  odd[2] = 0x02;  // an incompatibility flag we do not know
  c.parser.Feed(odd);
  EXPECT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.parser.counters().incompatible, 1);
  EXPECT_THROW(Encode(12345, {1}), std::invalid_argument);
  EXPECT_THROW(Encode(0, std::vector<std::uint8_t>(10, 1)), std::invalid_argument);  // HEARTBEAT is 9
}

}  // namespace
}  // namespace fpr::comms

namespace fpr::comms {
namespace {

using test::FromHex;
using test::Peer;
using test::ToHex;

template <typename T>
void Put(std::vector<std::uint8_t>& p, std::size_t offset, T v) {
  std::memcpy(p.data() + offset, &v, sizeof v);  // little-endian, as the wire (x86, ARM)
}

// The messages mavlink_peer.js sends, built here from the same field values.
std::vector<std::pair<MavlinkFrame, std::vector<std::uint8_t>>> SameMessages() {
  std::vector<std::pair<MavlinkFrame, std::vector<std::uint8_t>>> m;
  MavlinkFrame f;
  std::vector<std::uint8_t> hb(9, 0);
  Put<std::uint32_t>(hb, 0, 6u << 16);
  hb[4] = 2, hb[5] = 12, hb[6] = 0x81, hb[7] = 4, hb[8] = 3;
  f.sysid = 1, f.compid = 1, f.seq = 5, f.msgid = 0;
  m.emplace_back(f, hb);
  std::vector<std::uint8_t> sat(51, 0);  // with the thrust_body extension, zero
  Put<std::uint32_t>(sat, 0, 1234);
  const float q[4] = {0.5f, 0.5f, -0.5f, 0.5f};
  for (int k = 0; k < 4; ++k) Put<float>(sat, 4 + 4 * static_cast<std::size_t>(k), q[k]);
  Put<float>(sat, 32, 0.6f);
  sat[36] = 1, sat[37] = 1, sat[38] = 7;
  f.sysid = 255, f.compid = 190, f.seq = 9, f.msgid = 82;
  m.emplace_back(f, sat);
  std::vector<std::uint8_t> ts(18, 0);
  Put<std::int64_t>(ts, 8, 1234567890123);
  f.seq = 10, f.msgid = 111;
  m.emplace_back(f, ts);
  return m;
}

TEST(MavlinkFrame, AgreesWithNodeMavlinkBothWays) {
  const std::vector<std::string> theirs = Peer({"encode"});
  const auto ours = SameMessages();
  ASSERT_EQ(theirs.size(), ours.size());
  std::vector<std::string> our_hex;
  for (std::size_t k = 0; k < ours.size(); ++k) {
    // Theirs parsed by us: the same header and payload, zero-filled.
    Collected c;
    c.parser.Feed(FromHex(theirs[k]));
    ASSERT_EQ(c.frames.size(), 1u) << theirs[k];
    const MavlinkFrame& got = c.frames[0];
    EXPECT_EQ(got.msgid, ours[k].first.msgid);
    EXPECT_EQ(got.seq, ours[k].first.seq);
    EXPECT_EQ(got.sysid, ours[k].first.sysid);
    EXPECT_EQ(got.compid, ours[k].first.compid);
    for (std::size_t b = 0; b < ours[k].second.size(); ++b)
      EXPECT_EQ(got.payload[b], ours[k].second[b]) << k << ":" << b;
    // Ours encoded: the very bytes they send (the same truncation).
    std::array<std::uint8_t, kMavlinkMaxFrame> out{};
    const std::size_t n = EncodeFrame(ours[k].first, ours[k].second, out);
    our_hex.push_back(ToHex(std::span<const std::uint8_t>(out.data(), n)));
    EXPECT_EQ(our_hex.back(), theirs[k]);
  }
  // Ours parsed by them: every frame accepted (their CRC check) and read back.
  std::vector<std::string> args = {"decode"};
  args.insert(args.end(), our_hex.begin(), our_hex.end());
  const std::vector<std::string> decoded = Peer(args);
  ASSERT_EQ(decoded.size(), 3u);
  EXPECT_NE(decoded[0].find("\"customMode\":393216"), std::string::npos) << decoded[0];
  EXPECT_NE(decoded[1].find("\"q\":[0.5,0.5,-0.5,0.5]"), std::string::npos) << decoded[1];
  EXPECT_NE(decoded[1].find("\"typeMask\":7"), std::string::npos) << decoded[1];
  EXPECT_NE(decoded[2].find("\"ts1\":\"1234567890123\""), std::string::npos) << decoded[2];
}

}  // namespace
}  // namespace fpr::comms
