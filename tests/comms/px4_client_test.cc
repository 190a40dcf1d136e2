// The PX4 client's own logic, in process: the frame conversions checked
// against what the attitudes mean physically, the command protocol's resends
// and timeouts, the heartbeat watch, frames from other systems, signing.
// Its behaviour against a PX4 stand-in written on node-mavlink is in
// px4_offboard_test.cc.
#include "fpr/comms/px4_client.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace fpr::comms {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Px4Frames, AHeadingEastIsMinusNinetyDegreesOfYawInNorthWestUp) {
  // PX4: heading 90 degrees = nose east. East in north-west-up is -y.
  const Eigen::Quaterniond q_ned(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond q_OB = OurAttitudeFromPx4(q_ned);
  EXPECT_TRUE((q_OB * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));
  // The body's z (up in FLU) stays up.
  EXPECT_TRUE((q_OB * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
}

TEST(Px4Frames, NoseUpAndRightWingDownMeanTheSameInBothFrames) {
  // PX4: +10 degrees of pitch about FRD's y (right) lifts the nose (NED z is down).
  const Eigen::Quaterniond pitch(Eigen::AngleAxisd(0.1745, Eigen::Vector3d::UnitY()));
  const Eigen::Vector3d nose = OurAttitudeFromPx4(pitch) * Eigen::Vector3d::UnitX();
  EXPECT_GT(nose.z(), 0.17) << "the nose points up in z-up O";
  // +10 degrees of roll about forward puts the right wing down: in FLU the
  // left wing (+y) goes up.
  const Eigen::Quaterniond roll(Eigen::AngleAxisd(0.1745, Eigen::Vector3d::UnitX()));
  EXPECT_GT((OurAttitudeFromPx4(roll) * Eigen::Vector3d::UnitY()).z(), 0.17);
  // Rates: roll rate keeps its sign, pitch and yaw rates flip.
  EXPECT_TRUE(FluFromFrd(Eigen::Vector3d(0.1, 0.2, 0.3)).isApprox(Eigen::Vector3d(0.1, -0.2, -0.3)));
  // And back.
  const Eigen::Quaterniond any(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()));
  EXPECT_TRUE(Px4AttitudeFromOurs(OurAttitudeFromPx4(any)).isApprox(any, 1e-15));
  // A specific force at rest: PX4 reads -g on FRD z (up is -z), we +g on z.
  EXPECT_TRUE(FluFromFrd(Eigen::Vector3d(0, 0, -9.81)).isApprox(Eigen::Vector3d(0, 0, 9.81)));
}

// The client with its sent frames parsed back, and frames from "PX4" made here.
struct Harness {
  std::vector<MavlinkFrame> sent;
  MavlinkParser out_parser{[this](const MavlinkFrame& f) { sent.push_back(f); }};
  Px4Client client;
  std::uint8_t px4_seq = 0;
  explicit Harness(const Px4ClientConfig& c = {})
      : client(c, [this](std::span<const std::uint8_t> b) { out_parser.Feed(b); }) {}

  template <typename M>
  void FromPx4(const M& m, TimeNs now, std::uint8_t sysid = 1, std::uint8_t compid = 1) {
    std::array<std::uint8_t, kMavlinkMaxFrame> buf{};
    MavlinkFrame h;
    h.seq = px4_seq++;
    h.sysid = sysid;
    h.compid = compid;
    const std::size_t n = EncodeMessage(m, h, buf);
    client.HandleBytes(std::span<const std::uint8_t>(buf.data(), n), now);
  }
  void Heartbeat(TimeNs now, bool armed, std::uint8_t main_mode) {
    comms::Heartbeat h;
    h.type = 2;
    h.autopilot = mav::kAutopilotPx4;
    h.base_mode = static_cast<std::uint8_t>(mav::kModeFlagCustom | (armed ? mav::kModeFlagArmed : 0));
    h.custom_mode = static_cast<std::uint32_t>(main_mode) << 16;
    FromPx4(h, now);
  }
  std::vector<CommandLong> Commands(std::uint16_t id) const {
    std::vector<CommandLong> out;
    for (const MavlinkFrame& f : sent) {
      if (f.msgid == CommandLong::kId && CommandLong::Unpack(f).command == id) out.push_back(CommandLong::Unpack(f));
    }
    return out;
  }
};

constexpr TimeNs kMs = 1'000'000;

TEST(Px4Client, HeartbeatsAtOneHertzAndWatchesPx4s) {
  Harness h;
  for (TimeNs t = 0; t <= 3000 * kMs; t += 10 * kMs) h.client.Tick(t);
  int beats = 0;
  for (const MavlinkFrame& f : h.sent) {
    if (f.msgid != Heartbeat::kId) continue;
    ++beats;
    const Heartbeat b = Heartbeat::Unpack(f);
    EXPECT_EQ(b.type, mav::kTypeOnboardController);
    EXPECT_EQ(b.autopilot, mav::kAutopilotInvalid);
    EXPECT_EQ(f.compid, mav::kCompOnboardComputer);
  }
  EXPECT_EQ(beats, 4);  // at 0, 1, 2 and 3 s
  EXPECT_FALSE(h.client.status().connected);

  h.Heartbeat(3000 * kMs, true, mav::kPx4MainModeOffboard);
  EXPECT_TRUE(h.client.status().connected);
  EXPECT_TRUE(h.client.status().armed);
  EXPECT_TRUE(h.client.status().offboard());
  h.client.Tick(4400 * kMs);
  EXPECT_TRUE(h.client.status().connected) << "1.4 s: within the timeout";
  h.client.Tick(4600 * kMs);
  EXPECT_FALSE(h.client.status().connected) << "1.6 s without a heartbeat";
  EXPECT_EQ(h.client.counters().link_losses, 1);
}

TEST(Px4Client, FramesFromAnotherSystemOrAGroundStationAreIgnored) {
  Harness h;
  h.Heartbeat(0, false, 0);
  comms::Heartbeat other;
  other.type = 2;
  other.base_mode = mav::kModeFlagArmed;
  h.FromPx4(other, kMs, /*sysid=*/2);        // another vehicle on a shared radio
  h.FromPx4(other, kMs, 1, /*compid=*/100);  // a camera of ours
  comms::Heartbeat gcs;
  gcs.type = mav::kTypeGcs;
  gcs.base_mode = mav::kModeFlagArmed;
  h.FromPx4(gcs, kMs);  // QGroundControl speaking as sysid 1 (misconfigured)
  EXPECT_FALSE(h.client.status().armed);
  EXPECT_EQ(h.client.counters().wrong_system, 3);
}

TEST(Px4Client, ACommandIsResentWithItsConfirmationUntilAckedOrTimedOut) {
  Harness h;
  h.client.RequestArm(0);
  for (TimeNs t = 0; t <= 3000 * kMs; t += 10 * kMs) h.client.Tick(t);
  const std::vector<CommandLong> arms = h.Commands(mav::kCmdArmDisarm);
  ASSERT_EQ(arms.size(), 4u) << "the first try and three resends";
  for (std::size_t k = 0; k < arms.size(); ++k) {
    EXPECT_EQ(arms[k].confirmation, k);
    EXPECT_EQ(arms[k].param[0], 1.0f);
    EXPECT_EQ(arms[k].target_system, 1);
  }
  EXPECT_EQ(h.client.arm_status().state, CommandStatus::State::kTimedOut);

  // Acked at the second try: no more resends.
  h.client.RequestOffboard(3000 * kMs);
  h.client.Tick(3600 * kMs);
  CommandAck ack;
  ack.command = mav::kCmdDoSetMode;
  ack.result = mav::kResultTemporarilyRejected;
  h.FromPx4(ack, 3610 * kMs);
  for (TimeNs t = 3610 * kMs; t <= 6000 * kMs; t += 10 * kMs) h.client.Tick(t);
  const std::vector<CommandLong> modes = h.Commands(mav::kCmdDoSetMode);
  ASSERT_EQ(modes.size(), 2u);
  EXPECT_EQ(modes[0].param[0], 1.0f);
  EXPECT_EQ(modes[0].param[1], 6.0f);
  EXPECT_EQ(h.client.mode_status().state, CommandStatus::State::kRejected);
  EXPECT_EQ(h.client.mode_status().result, mav::kResultTemporarilyRejected);
}

TEST(Px4Client, AsksForTheStreamsOnceHeard) {
  Px4ClientConfig c;
  c.attitude_rate_hz = 250;
  c.imu_rate_hz = 50;
  Harness h(c);
  h.client.Tick(0);
  EXPECT_TRUE(h.Commands(mav::kCmdSetMessageInterval).empty()) << "not before PX4 is heard";
  h.Heartbeat(kMs, false, 0);
  CommandAck ack;
  ack.command = mav::kCmdSetMessageInterval;
  EXPECT_EQ(h.Commands(mav::kCmdSetMessageInterval).size(), 1u) << "one at a time";
  for (int k = 0; k < 4; ++k) {
    h.FromPx4(ack, (2 + k) * kMs);
    h.client.Tick((2 + k) * kMs);
  }
  const std::vector<CommandLong> asks = h.Commands(mav::kCmdSetMessageInterval);
  ASSERT_EQ(asks.size(), 4u);
  EXPECT_EQ(asks[0].param[0], 31.0f);
  EXPECT_EQ(asks[0].param[1], 4000.0f);  // us
  EXPECT_EQ(asks[1].param[0], 105.0f);
  EXPECT_EQ(asks[1].param[1], 20000.0f);
  EXPECT_EQ(asks[2].param[0], 331.0f);
  EXPECT_EQ(asks[3].param[0], 245.0f);  // EXTENDED_SYS_STATE: PX4's land detector
  EXPECT_EQ(asks[3].param[1], 200000.0f);
  EXPECT_TRUE(h.client.streams_configured());
}

TEST(Px4Client, SetpointsCarryTypeMaskSevenAndTheFrdAttitude) {
  Harness h;
  const Eigen::Quaterniond q_OB(Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitZ()));  // nose east
  h.client.SendSetpoint(1234 * kMs, q_OB, 0.55);
  h.client.SendSetpoint(1254 * kMs, q_OB, 1.7);
  ASSERT_EQ(h.sent.size(), 2u);
  const SetAttitudeTarget s = SetAttitudeTarget::Unpack(h.sent[0]);
  EXPECT_EQ(s.type_mask, 7);
  EXPECT_EQ(s.time_boot_ms, 1234u);
  EXPECT_FLOAT_EQ(s.thrust, 0.55f);
  const Eigen::Quaterniond q_ned(s.q[0], s.q[1], s.q[2], s.q[3]);
  EXPECT_TRUE((q_ned * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d(0, 1, 0), 1e-6)) << "east in NED";
  EXPECT_FLOAT_EQ(SetAttitudeTarget::Unpack(h.sent[1]).thrust, 1.0f) << "clamped";
}

TEST(Px4Client, AttitudeAndImuSamplesInOurFramesOnOurClock) {
  Harness h;
  h.Heartbeat(0, false, 0);
  // Answer the client's TIMESYNC requests as PX4 would, its clock 2 s behind ours.
  for (TimeNs t = 0; t < 1000 * kMs; t += 10 * kMs) {
    const std::size_t before = h.sent.size();
    h.client.Tick(t);
    for (std::size_t k = before; k < h.sent.size(); ++k) {
      if (h.sent[k].msgid != Timesync::kId) continue;
      Timesync reply;
      reply.tc1 = t - 2000 * kMs;
      reply.ts1 = Timesync::Unpack(h.sent[k]).ts1;
      h.FromPx4(reply, t);
    }
  }
  ASSERT_TRUE(h.client.clock().converged());
  AttitudeQuaternion a;
  a.time_boot_ms = 5000;  // our 7.0 s
  a.q = {1, 0, 0, 0};
  a.rollspeed = 0.1f;
  a.pitchspeed = 0.2f;
  a.yawspeed = 0.3f;
  std::vector<AttitudeSample> got;
  h.client.on_attitude([&](const AttitudeSample& s) { got.push_back(s); });
  h.FromPx4(a, 7001 * kMs);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].time_mapped);
  EXPECT_NEAR(SecondsFromNs(got[0].t_ns), 7.0, 1e-6);
  EXPECT_TRUE(got[0].w_B.isApprox(Eigen::Vector3d(0.1, -0.2, -0.3), 1e-6));
  // A NaN attitude is not passed on.
  a.q = {std::nanf(""), 0, 0, 0};
  h.FromPx4(a, 7002 * kMs);
  EXPECT_EQ(got.size(), 1u);
  EXPECT_EQ(h.client.counters().unused_messages, 1);
  // Nor a zero quaternion (Eigen would keep it zero, read as the identity:
  // the MAVLink fuzz target's find), nor one far from unit.
  a.q = {0, 0, 0, 0};
  h.FromPx4(a, 7003 * kMs);
  a.q = {0.5f, 0, 0, 0};
  h.FromPx4(a, 7004 * kMs);
  EXPECT_EQ(got.size(), 1u);
  EXPECT_EQ(h.client.counters().unused_messages, 3);
}

TEST(Px4Client, TheBodyVelocityFromOdometryInEitherFrame) {
  Harness h;
  h.Heartbeat(0, false, 0);
  Odometry o;
  o.child_frame_id = Odometry::kFrameBodyFrd;
  o.vx = 1.0f, o.vy = 0.5f, o.vz = -0.25f;  // forward, right, up (FRD)
  h.FromPx4(o, kMs);
  ASSERT_TRUE(h.client.last_velocity());
  EXPECT_TRUE(h.client.last_velocity()->v_WB_B.isApprox(Eigen::Vector3d(1.0, -0.5, 0.25)));
  // In NED, nose east: moving east at 2 m/s is moving forward.
  o.child_frame_id = Odometry::kFrameLocalNed;
  const Eigen::Quaterniond east(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  o.q = {static_cast<float>(east.w()), 0, 0, static_cast<float>(east.z())};
  o.vx = 0, o.vy = 2, o.vz = 0;
  h.FromPx4(o, 2 * kMs);
  EXPECT_TRUE(h.client.last_velocity()->v_WB_B.isApprox(Eigen::Vector3d(2, 0, 0), 1e-6))
      << h.client.last_velocity()->v_WB_B.transpose();
  // No estimate (NaN): nothing passed on.
  o.vx = std::nanf("");
  h.FromPx4(o, 3 * kMs);
  EXPECT_EQ(h.client.counters().no_velocity, 1);
}

// Hostile input on the link: a second of 10,000 frames a second, mixing
// random bytes, frames cut short, frames with a bad CRC, oversize lengths
// and another system's heartbeats claiming to be armed. None crashes the
// client, none is taken for PX4, each is counted; PX4's own heartbeat in
// the middle of it still gets through.
TEST(Px4Client, AFloodOfBogusFramesIsCountedAndChangesNothing) {
  Harness h;
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  comms::Heartbeat armed;
  armed.type = 2;
  armed.base_mode = mav::kModeFlagArmed;
  std::array<std::uint8_t, kMavlinkMaxFrame> buf{};
  MavlinkFrame other;
  other.sysid = 7;
  other.compid = 1;
  const std::size_t n = EncodeMessage(armed, other, buf);
  for (int k = 0; k < 10'000; ++k) {
    std::vector<std::uint8_t> junk;
    switch (k % 4) {
      case 0:  // random bytes, with magic bytes among them
        for (int j = 0; j < 40; ++j) junk.push_back(static_cast<std::uint8_t>(j % 9 == 0 ? 0xFD : byte(rng)));
        break;
      case 1:  // another system's frame, whole
        junk.assign(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
        break;
      case 2:  // the same with a flipped payload byte (bad CRC)
        junk.assign(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
        junk[12] ^= 0x40;
        break;
      case 3:  // cut short
        junk.assign(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n / 2));
        break;
    }
    h.client.HandleBytes(junk, k * 100'000);
    if (k == 5000) h.Heartbeat(k * 100'000, false, 0);
  }
  EXPECT_TRUE(h.client.status().heard) << "PX4's heartbeat found in the flood";
  EXPECT_FALSE(h.client.status().armed) << "no other system's frame taken for PX4";
  // Most of the 2500 foreign frames are seen and refused; not all: a random
  // 0xFD whose header names an unknown message is skipped over its declared
  // length (its CRC cannot be checked), as MAVLink parsers do, and may take
  // the next real frame with it.
  EXPECT_GT(h.client.counters().wrong_system, 2000);
  EXPECT_GT(h.client.parser_counters().bad_crc, 2000);
  EXPECT_GT(h.client.parser_counters().garbage_bytes, 10'000);
}

TEST(Px4Client, SignsWhatItSendsAndDropsWhatIsNotSigned) {
  Px4ClientConfig c;
  SigningKey key{};
  key.fill(0x42);
  c.signing_key = key;
  c.unix_minus_monotonic_ns = 1'765'000'000LL * kNsPerSecond;
  Harness h(c);
  h.client.Tick(0);
  h.client.SendSetpoint(0, Eigen::Quaterniond::Identity(), 0.5);
  h.client.SendSetpoint(0, Eigen::Quaterniond::Identity(), 0.5);  // same instant: still a newer stamp
  SignatureVerifier verify(key);
  ASSERT_EQ(h.sent.size(), 3u);
  for (const MavlinkFrame& f : h.sent) {
    EXPECT_EQ(verify.Check(f, SigningTimestamp(c.unix_minus_monotonic_ns)), SignatureCheck::kAccepted);
  }
  h.Heartbeat(kMs, true, 0);  // unsigned
  EXPECT_FALSE(h.client.status().heard);
  ASSERT_NE(h.client.signing_counters(), nullptr);
  EXPECT_EQ(h.client.signing_counters()->unsigned_frames, 1);
}

}  // namespace
}  // namespace fpr::comms
