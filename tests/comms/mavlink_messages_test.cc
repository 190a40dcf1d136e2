// The message layouts against node-mavlink 2.3.0's (tests/comms/
// mavlink_peer.js `messages`): its frames unpacked here give the values it
// was given, and the same values packed here give its bytes.
#include "fpr/comms/mavlink_messages.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <string>
#include <vector>

#include "mavlink_peer.h"

namespace fpr::comms {
namespace {

MavlinkFrame ParseHex(const std::string& hex) { return test::ParseOne(test::FromHex(hex)); }

template <typename Message>
std::string Hex(const Message& m, std::uint8_t sysid, std::uint8_t compid, std::uint8_t seq) {
  MavlinkFrame h;
  h.sysid = sysid, h.compid = compid, h.seq = seq;
  std::array<std::uint8_t, kMavlinkMaxFrame> out{};
  const std::size_t n = EncodeMessage(m, h, out);
  return test::ToHex(std::span<const std::uint8_t>(out.data(), n));
}

TEST(MavlinkMessages, LayoutsAgreeWithNodeMavlink) {
  const std::vector<std::string> theirs = test::Peer({"messages"});
  ASSERT_EQ(theirs.size(), 6u);

  AttitudeQuaternion aq;
  aq.time_boot_ms = 4000000001u;
  aq.q = {0.9f, -0.1f, 0.2f, -0.3f};
  aq.rollspeed = 0.01f, aq.pitchspeed = -0.02f, aq.yawspeed = 0.5f;
  aq.repr_offset_q = {1, 0, 0, 0.25f};
  const AttitudeQuaternion aq2 = AttitudeQuaternion::Unpack(ParseHex(theirs[0]));
  EXPECT_EQ(aq2.time_boot_ms, aq.time_boot_ms);
  EXPECT_EQ(aq2.q, aq.q);
  EXPECT_EQ(aq2.yawspeed, aq.yawspeed);
  EXPECT_EQ(aq2.repr_offset_q, aq.repr_offset_q);
  EXPECT_EQ(Hex(aq, 1, 1, 11), theirs[0]);

  CommandLong cl;
  cl.param = {1, 21196, -3, 4.5f, 5, 6, 7};
  cl.command = 400, cl.target_system = 1, cl.target_component = 1, cl.confirmation = 2;
  const CommandLong cl2 = CommandLong::Unpack(ParseHex(theirs[1]));
  EXPECT_EQ(cl2.param, cl.param);
  EXPECT_EQ(cl2.command, 400);
  EXPECT_EQ(cl2.confirmation, 2);
  EXPECT_EQ(Hex(cl, 255, 190, 12), theirs[1]);

  CommandAck ack;
  ack.command = 176, ack.result = 4, ack.progress = 50, ack.result_param2 = -123456;
  ack.target_system = 255, ack.target_component = 190;
  const CommandAck ack2 = CommandAck::Unpack(ParseHex(theirs[2]));
  EXPECT_EQ(ack2.command, 176);
  EXPECT_EQ(ack2.result, 4);
  EXPECT_EQ(ack2.result_param2, -123456);
  EXPECT_EQ(ack2.target_component, 190);
  EXPECT_EQ(Hex(ack, 1, 1, 13), theirs[2]);

  HighresImu imu;
  imu.time_usec = 123456789012345ull;
  imu.acc = {0.1f, -0.2f, -9.81f}, imu.gyro = {0.01f, -0.02f, 0.03f}, imu.mag = {0.2f, 0.1f, -0.4f};
  imu.abs_pressure = 1013.25f, imu.diff_pressure = 0.5f, imu.pressure_alt = 120.5f, imu.temperature = 31.5f;
  imu.fields_updated = 0x1FFF, imu.id = 2;
  const HighresImu imu2 = HighresImu::Unpack(ParseHex(theirs[3]));
  EXPECT_EQ(imu2.time_usec, imu.time_usec);
  EXPECT_EQ(imu2.gyro, imu.gyro);
  EXPECT_EQ(imu2.temperature, imu.temperature);
  EXPECT_EQ(imu2.fields_updated, 0x1FFF);
  EXPECT_EQ(imu2.id, 2);
  EXPECT_EQ(Hex(imu, 1, 1, 14), theirs[3]);

  Odometry od;
  od.time_usec = 987654321098ull;
  od.frame_id = Odometry::kFrameLocalNed, od.child_frame_id = Odometry::kFrameBodyFrd;
  od.x = 1.5f, od.y = -2.5f, od.z = -0.75f;
  od.q = {0.8f, 0.1f, -0.2f, 0.3f};
  od.vx = 0.25f, od.vy = -0.5f, od.vz = 0.125f;
  od.rollspeed = 0.01f, od.pitchspeed = -0.02f, od.yawspeed = 0.03f;
  for (int k = 0; k < 21; ++k) {
    od.pose_covariance[static_cast<std::size_t>(k)] = static_cast<float>(k + 1);
    od.velocity_covariance[static_cast<std::size_t>(k)] = -static_cast<float>(k + 1);
  }
  od.reset_counter = 7, od.estimator_type = 3, od.quality = -1;
  const Odometry od2 = Odometry::Unpack(ParseHex(theirs[4]));
  EXPECT_EQ(od2.time_usec, od.time_usec);
  EXPECT_EQ(od2.vy, od.vy);
  EXPECT_EQ(od2.velocity_covariance, od.velocity_covariance);
  EXPECT_EQ(od2.child_frame_id, Odometry::kFrameBodyFrd);
  EXPECT_EQ(od2.quality, -1);
  EXPECT_EQ(Hex(od, 1, 1, 15), theirs[4]);

  SetupSigning ss;
  ss.target_system = 1, ss.target_component = 1, ss.initial_timestamp = 60466176000000ull;
  for (std::size_t k = 0; k < 32; ++k) ss.secret_key[k] = static_cast<std::uint8_t>((k * 7 + 3) % 256);
  const SetupSigning ss2 = SetupSigning::Unpack(ParseHex(theirs[5]));
  EXPECT_EQ(ss2.initial_timestamp, ss.initial_timestamp);
  EXPECT_EQ(ss2.target_system, 1);
  EXPECT_EQ(ss2.secret_key, ss.secret_key);
  EXPECT_EQ(Hex(ss, 255, 190, 16), theirs[5]);
}

// The other messages round-trip through the framing (their layouts are in
// node-mavlink's test of the framing: HEARTBEAT, SET_ATTITUDE_TARGET, TIMESYNC).
TEST(MavlinkMessages, SetAttitudeTargetAndTimesyncRoundTripWithTheirExtensions) {
  SetAttitudeTarget s;
  s.time_boot_ms = 99, s.q = {0.7f, 0.1f, -0.1f, 0.7f}, s.thrust = 0.55f, s.type_mask = 7;
  s.target_system = 1, s.target_component = 1, s.thrust_body = {0, 0, -0.55f};
  const SetAttitudeTarget s2 = SetAttitudeTarget::Unpack(ParseHex(Hex(s, 255, 190, 1)));
  EXPECT_EQ(s2.q, s.q);
  EXPECT_EQ(s2.thrust, s.thrust);
  EXPECT_EQ(s2.type_mask, 7);
  EXPECT_EQ(s2.thrust_body, s.thrust_body);
  Timesync t{-5, 1234567890123456789, 1, 1};
  const Timesync t2 = Timesync::Unpack(ParseHex(Hex(t, 255, 190, 2)));
  EXPECT_EQ(t2.tc1, -5);
  EXPECT_EQ(t2.ts1, t.ts1);
  EXPECT_EQ(t2.target_component, 1);
  Heartbeat h{(4u << 16) | (6u << 24), 2, 12, 0x81, 4, 3};
  const Heartbeat h2 = Heartbeat::Unpack(ParseHex(Hex(h, 1, 1, 3)));
  EXPECT_EQ(h2.custom_mode, h.custom_mode);
  EXPECT_EQ(h2.base_mode, 0x81);
}

}  // namespace
}  // namespace fpr::comms
