// The simulated PX4 against the offboard client fpr-drone flies with
// (comms::Px4Client, itself checked against a node-mavlink stand-in of PX4
// in comms_px4_offboard_test), wired back to back in process on one
// simulated clock: the streams and their frames, PX4's OFFBOARD rules, the
// offboard-loss failsafe and its descent, the land detector, the disarm
// rules, the preflight auto-disarm, signing and the boot clock's drift.
#include "fpr/sitl/simulated_px4.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "fpr/common/pose.h"
#include "fpr/comms/px4_client.h"

namespace fpr::sitl {
namespace {

constexpr TimeNs kStep = 4'000'000;  // the autopilot's 250 Hz
const control::ThrustCurve kCurve{26.0, 0.3};

struct Pair {
  std::optional<comms::Px4Client> client;
  std::optional<SimulatedPx4> px4;
  TimeNs t = 0;
  VehicleReading reading;
  long attitudes = 0, imus = 0, velocities = 0;
  std::vector<std::string> events;
  TimeNs client_offset = 123'456'789'000;  // the companion's clock is not the simulation's

  explicit Pair(SimulatedPx4Config pc = {}, comms::Px4ClientConfig cc = {}) {
    px4.emplace(pc, kCurve, [this](std::span<const std::uint8_t> b) { client->HandleBytes(b, t + client_offset); });
    client.emplace(cc, [this](std::span<const std::uint8_t> b) { px4->HandleBytes(b, t); });
    client->on_attitude([this](const comms::AttitudeSample&) { ++attitudes; });
    client->on_imu([this](const comms::ImuSample&) { ++imus; });
    client->on_velocity([this](const comms::VelocitySample&) { ++velocities; });
    px4->on_event([this](TimeNs, const std::string& e) { events.push_back(e); });
  }
  // Runs for `seconds`; with `stream` the client sends a setpoint every 20 ms.
  void Run(double seconds, bool stream = false, double thrust = 0.5) {
    const TimeNs end = t + NsFromSeconds(seconds);
    while (t < end) {
      px4->Tick(t, reading);
      client->Tick(t + client_offset);
      if (stream && (t / kStep) % 5 == 0) client->SendSetpoint(t + client_offset, setpoint_q, thrust);
      t += kStep;
    }
  }
  Eigen::Quaterniond setpoint_q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  // PX4's order without a local position: connected, 1.2 s of setpoints,
  // OFFBOARD asked, armed in it, and flown for `then` s.
  void Takeoff(double thrust, double then) {
    Run(1.0);
    Run(1.2, true, thrust);
    client->RequestOffboard(t + client_offset);
    Run(0.1, true, thrust);
    client->RequestArm(t + client_offset);
    Run(then, true, thrust);
  }
};

TEST(SimulatedPx4, StreamsAtTheRatesAskedAndInOurFramesThroughTheClient) {
  Pair p;
  p.reading.q_OB = RotationFromRollPitchYaw(Eigen::Vector3d(0.05, -0.1, 0.7));
  p.reading.w_B = Eigen::Vector3d(0.1, -0.2, 0.3);
  p.reading.f_B = Eigen::Vector3d(0.2, 0.1, 9.81);
  p.reading.v_WB_B = Eigen::Vector3d(0.5, -0.2, 0.1);
  p.Run(2.0);
  ASSERT_TRUE(p.client->status().connected);
  EXPECT_TRUE(p.client->streams_configured()) << "every SET_MESSAGE_INTERVAL answered ACCEPTED";
  const long a0 = p.attitudes, i0 = p.imus, v0 = p.velocities;
  p.Run(4.0);
  // 250 Hz of attitude (one per autopilot step), 50 of IMU and odometry.
  EXPECT_NEAR(static_cast<double>(p.attitudes - a0) / 4.0, 250.0, 1.0);
  EXPECT_NEAR(static_cast<double>(p.imus - i0) / 4.0, 50.0, 1.0);
  EXPECT_NEAR(static_cast<double>(p.velocities - v0) / 4.0, 50.0, 1.0);
  // What the client reads is what the vehicle is (float precision on the wire).
  const comms::AttitudeSample& a = *p.client->last_attitude();
  EXPECT_LT(a.q_OB.angularDistance(p.reading.q_OB), 1e-6);
  EXPECT_TRUE(a.w_B.isApprox(p.reading.w_B, 1e-6));
  EXPECT_TRUE(p.client->last_imu()->a_B.isApprox(p.reading.f_B, 1e-6));
  EXPECT_TRUE(p.client->last_velocity()->v_WB_B.isApprox(p.reading.v_WB_B, 1e-6));
  EXPECT_EQ(p.client->counters().no_velocity, 0);
  // Its stamps, mapped by TIMESYNC onto the client's clock, are the simulation's time.
  ASSERT_TRUE(a.time_mapped);
  EXPECT_NEAR(SecondsFromNs(a.t_ns - p.client_offset - (p.t - kStep)), 0.0, 1.5e-3);
}

TEST(SimulatedPx4, TheBootClockDriftsAndTheClientMapsIt) {
  SimulatedPx4Config c;
  c.clock_drift_ppm = 500;
  Pair p(c);
  p.Run(20.0);
  const comms::AttitudeSample& a = *p.client->last_attitude();
  ASSERT_TRUE(a.time_mapped);
  // 20 s at 500 ppm is 10 ms of drift: mapped out to within the 1 ms stamp resolution.
  EXPECT_NEAR(SecondsFromNs(a.t_ns - p.client_offset - (p.t - kStep)), 0.0, 1.5e-3);
  EXPECT_GT(std::abs(SecondsFromNs(p.px4->BootNs(p.t) - p.t)), 9e-3);
}

// Without a local position PX4 arms only in OFFBOARD (POSCTL's requirements
// fail), and enters OFFBOARD only on a running stream.
TEST(SimulatedPx4, ArmsOnlyInOffboardWhichNeedsARunningStreamThenTheSetpointIsFlown) {
  Pair p;
  p.Run(1.0);
  p.client->RequestArm(p.t + p.client_offset);
  p.Run(0.1);
  EXPECT_FALSE(p.px4->armed()) << "POSCTL without a local position";
  EXPECT_EQ(p.client->arm_status().result, comms::mav::kResultDenied);
  EXPECT_FALSE(p.client->status().armed);
  p.client->RequestOffboard(p.t + p.client_offset);
  p.Run(0.1);
  EXPECT_FALSE(p.px4->offboard()) << "no setpoint stream yet";
  EXPECT_EQ(p.client->mode_status().result, comms::mav::kResultTemporarilyRejected);
  p.Run(1.0, true, 0.55);
  p.client->RequestOffboard(p.t + p.client_offset);
  p.Run(0.1, true, 0.55);
  ASSERT_TRUE(p.px4->offboard());
  EXPECT_TRUE(p.client->status().offboard());
  EXPECT_FALSE(p.px4->armed());
  // The arm, and the client knows it from the ACK, before any heartbeat.
  const long heartbeats = p.client->counters().heartbeats_in;
  p.client->RequestArm(p.t + p.client_offset);
  for (int k = 0; k < 10 && !p.client->status().armed; ++k) p.Run(0.004, true, 0.55);
  EXPECT_TRUE(p.px4->armed());
  EXPECT_TRUE(p.client->status().armed);
  EXPECT_EQ(p.client->arm_status().state, comms::CommandStatus::State::kAccepted);
  EXPECT_LE(p.client->counters().heartbeats_in, heartbeats + 1) << "within a few ms: the ACK said so";
  p.Run(0.1, true, 0.55);
  EXPECT_LT(p.px4->command().q_OB.angularDistance(p.setpoint_q), 1e-6);
  EXPECT_NEAR(p.px4->command().thrust, 0.55, 1e-6);
  EXPECT_EQ(p.px4->counters().bad_type_mask, 0);
  EXPECT_EQ(p.px4->counters().wrong_target, 0);
  // In flight a disarm is denied; the kill is not.
  p.client->RequestDisarm(p.t + p.client_offset);
  p.Run(0.1, true, 0.55);
  EXPECT_TRUE(p.px4->armed());
  EXPECT_EQ(p.client->arm_status().result, comms::mav::kResultDenied);
  p.client->RequestKill(p.t + p.client_offset);
  p.Run(0.1, true, 0.55);
  EXPECT_FALSE(p.px4->armed());
  EXPECT_EQ(p.px4->counters().kills, 1);
}

// A disarm is PX4's to allow: only once its land detector says landed
// (idle thrust, no vertical motion, for land_trigger_s), which the client
// hears in EXTENDED_SYS_STATE.
TEST(SimulatedPx4, ADisarmWaitsForTheLandDetector) {
  Pair p;
  p.Takeoff(0.5, 0.5);
  ASSERT_TRUE(p.px4->offboard());
  ASSERT_TRUE(p.px4->armed());
  p.Run(0.5, true, 0.5);
  EXPECT_FALSE(p.px4->landed());
  EXPECT_EQ(p.client->status().landed_state, comms::ExtendedSysState::kInAir);
  // Idle thrust, no motion: at once the disarm is denied ...
  p.Run(0.1, true, 0.1);
  p.client->RequestDisarm(p.t + p.client_offset);
  p.Run(0.1, true, 0.1);
  EXPECT_TRUE(p.px4->armed()) << "not yet landed";
  EXPECT_EQ(p.client->arm_status().result, comms::mav::kResultDenied);
  EXPECT_FALSE(p.client->status().landed());
  // ... and a second later the detector says landed, and then it is taken.
  p.Run(1.2, true, 0.1);
  EXPECT_TRUE(p.px4->landed());
  EXPECT_TRUE(p.client->status().landed());
  p.client->RequestDisarm(p.t + p.client_offset);
  p.Run(0.1, true, 0.1);
  EXPECT_FALSE(p.px4->armed());
}

TEST(SimulatedPx4, OffboardLossLandsByDescentAndDisarmsAfterTouchdown) {
  Pair p;
  p.Takeoff(0.5, 0.5);
  ASSERT_TRUE(p.px4->offboard());
  const TimeNs last = p.t;
  // The companion stops (killed): COM_OF_LOSS_T later, AUTO.LAND.
  while (p.px4->offboard() && p.t < last + NsFromSeconds(3)) p.Run(0.004);
  EXPECT_TRUE(p.px4->landing());
  EXPECT_NEAR(SecondsFromNs(p.t - last), 1.0, 0.03);
  EXPECT_EQ(p.px4->counters().offboard_lost, 1);
  p.Run(0.1);
  EXPECT_EQ(p.client->status().main_mode(), 4) << "the client sees AUTO in PX4's heartbeat";
  // Level, its heading held.
  EXPECT_NEAR(RollPitchYawFromRotation(p.px4->command().q_OB.toRotationMatrix()).head<2>().norm(), 0.0, 1e-9);
  // Descending at the land speed: the hover thrust, held.
  const double hover = kCurve.Newtons(0.5);
  p.reading.v_up = -0.7;
  p.Run(1.0);
  EXPECT_NEAR(kCurve.Newtons(p.px4->command().thrust), hover, 0.05 * hover);
  // Not descending (held up): less thrust, to descend.
  p.reading.v_up = 0.0;
  p.Run(0.2);
  EXPECT_LT(kCurve.Newtons(p.px4->command().thrust), 0.9 * hover);
  // On the ground: the integrator winds the thrust down, the detector sees
  // no motion at low thrust for 1 s, and disarms 2 s (COM_DISARM_LAND) later.
  p.Run(10.0);
  EXPECT_FALSE(p.px4->armed());
  EXPECT_EQ(p.px4->counters().auto_disarms, 1);
  EXPECT_FALSE(p.client->status().armed);
}

TEST(SimulatedPx4, ArmedWithoutTakingOffItDisarmsAfterComDisarmPrflt) {
  Pair p;
  p.Takeoff(0.1, 0.0);  // armed in OFFBOARD at idle thrust: never in the air
  ASSERT_TRUE(p.px4->armed());
  p.Run(9.3, true, 0.1);
  EXPECT_TRUE(p.px4->armed());
  p.Run(1.0, true, 0.1);
  EXPECT_FALSE(p.px4->armed());
  EXPECT_EQ(p.px4->counters().auto_disarms, 1);
}

TEST(SimulatedPx4, SignedBothWaysOrNothingGetsThrough) {
  comms::SigningKey key{};
  for (std::size_t k = 0; k < key.size(); ++k) key[k] = static_cast<std::uint8_t>(7 * k + 1);
  const TimeNs unix_offset = 1'700'000'000LL * kNsPerSecond;
  SimulatedPx4Config pc;
  pc.has_local_position = true;  // arming in POSCTL: these test signing, not PX4's modes
  pc.signing_key = key;
  pc.unix_minus_sim_ns = unix_offset;
  comms::Px4ClientConfig cc;
  cc.signing_key = key;
  cc.unix_minus_monotonic_ns = unix_offset - Pair().client_offset;  // one Unix time on both ends
  {
    Pair p(pc, cc);
    p.Run(2.0);
    p.client->RequestArm(p.t + p.client_offset);
    p.Run(0.2);
    EXPECT_TRUE(p.px4->armed());
    EXPECT_GT(p.attitudes, 200);
    EXPECT_EQ(p.px4->signing_counters()->bad_signature + p.px4->signing_counters()->unsigned_frames, 0);
    EXPECT_EQ(p.client->signing_counters()->bad_signature + p.client->signing_counters()->unsigned_frames, 0);
  }
  // The companion without the key: nothing it sends is taken, and it takes
  // nothing of what the vehicle sends.
  comms::Px4ClientConfig unsigned_client;
  Pair p(pc, unsigned_client);
  p.Run(2.0);
  p.client->RequestArm(p.t + p.client_offset);
  p.Run(1.0);
  EXPECT_FALSE(p.px4->armed());
  EXPECT_EQ(p.px4->counters().frames_in, 0);
  EXPECT_GT(p.px4->signing_counters()->unsigned_frames, 5);
  // (An unsigned client accepts signed frames: MAVLink leaves that to the
  // receiver's policy; fpr-drone with a key refuses unsigned ones.)
}

// Provisioning as a lab does it (fpr-keys mavlink-setup): an unsigned link,
// SETUP_SIGNING, then every frame signed and checked both ways; a stranger
// can neither replace the key unsigned nor replay a signed frame.
TEST(SimulatedPx4, SetupSigningProvisionsTheKeyAndThenOnlySignedFramesCount) {
  comms::SigningKey key{};
  for (std::size_t k = 0; k < key.size(); ++k) key[k] = static_cast<std::uint8_t>(11 * k + 5);
  const TimeNs unix_offset = 1'700'000'000LL * kNsPerSecond;
  SimulatedPx4Config pc;
  pc.has_local_position = true;  // arming in POSCTL: this tests signing, not PX4's modes
  pc.unix_minus_sim_ns = unix_offset;
  comms::Px4ClientConfig cc;
  cc.unix_minus_monotonic_ns = unix_offset - Pair().client_offset;
  Pair p(pc, cc);
  p.Run(1.0);
  ASSERT_TRUE(p.client->status().heard);
  EXPECT_EQ(p.px4->signing_counters(), nullptr) << "no key yet";
  p.client->ProvisionSigning(p.t + p.client_offset, key);
  p.Run(1.0);
  EXPECT_EQ(p.px4->counters().signing_setups, 1) << "three copies, one key taken";
  ASSERT_NE(p.px4->signing_counters(), nullptr);
  ASSERT_NE(p.client->signing_counters(), nullptr);
  EXPECT_GT(p.client->signing_counters()->accepted, 200) << "the vehicle signs with the new key";
  const long accepted = p.px4->signing_counters()->accepted;
  p.client->RequestArm(p.t + p.client_offset);
  p.Run(0.2);
  EXPECT_TRUE(p.px4->armed()) << "the client's signed arm is taken";
  EXPECT_GT(p.px4->signing_counters()->accepted, accepted);

  // A stranger without the key: an unsigned SETUP_SIGNING with its own key.
  std::array<std::uint8_t, comms::kMavlinkMaxFrame> buf{};
  comms::SetupSigning theirs;
  theirs.target_system = 1;
  theirs.secret_key.fill(0x42);
  comms::MavlinkFrame h;
  h.sysid = 200, h.compid = 190, h.msgid = comms::SetupSigning::kId;
  std::array<std::uint8_t, comms::SetupSigning::kLength> payload{};
  theirs.Pack(payload.data());
  const std::size_t n = comms::EncodeFrame(h, payload, buf);
  const long unsigned_before = p.px4->signing_counters()->unsigned_frames;
  p.px4->HandleBytes(std::span<const std::uint8_t>(buf.data(), n), p.t);
  EXPECT_EQ(p.px4->signing_counters()->unsigned_frames, unsigned_before + 1) << "refused and counted";
  EXPECT_EQ(p.px4->counters().signing_setups, 1) << "the key stays";
  // A signed frame seen twice (a replay of a captured one): the second refused.
  comms::FrameWriter w(255, 190, key);
  comms::CommandLong disarm;
  disarm.command = 400, disarm.target_system = 1, disarm.target_component = 1;
  const std::span<const std::uint8_t> frame = w.Encode(disarm, p.t + unix_offset + 1'000'000'000);
  const std::vector<std::uint8_t> copy(frame.begin(), frame.end());
  p.px4->HandleBytes(copy, p.t);
  const long replayed = p.px4->signing_counters()->replayed;
  p.px4->HandleBytes(copy, p.t);
  EXPECT_EQ(p.px4->signing_counters()->replayed, replayed + 1);
}

}  // namespace
}  // namespace fpr::sitl
