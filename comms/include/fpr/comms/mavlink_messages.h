// The MAVLink 2 messages the flight program exchanges with PX4, as plain
// structs with their wire layout (fields sorted by size, extensions last:
// message_definitions v1.0; offsets in the comments). Pack writes a full
// payload (extensions included, zero where unset: the framing truncates the
// zeros); Unpack reads a received frame's zero-filled payload. Units and
// frames are MAVLink's (NED/FRD, normalized thrust): the PX4 client converts
// them to ours, once.
#pragma once

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>

#include "fpr/comms/mavlink_frame.h"

namespace fpr::comms {

static_assert(std::endian::native == std::endian::little, "MAVLink payloads are little-endian; so must the host be");

namespace wire {
template <typename T>
void Put(std::uint8_t* payload, std::size_t offset, T v) {
  std::memcpy(payload + offset, &v, sizeof v);
}
template <typename T>
T Get(const std::uint8_t* payload, std::size_t offset) {
  T v;
  std::memcpy(&v, payload + offset, sizeof v);
  return v;
}
}  // namespace wire

struct Heartbeat {  // #0
  static constexpr std::uint32_t kId = 0;
  static constexpr std::size_t kLength = 9;
  std::uint32_t custom_mode = 0;     // @0; PX4: main mode in bits 16-23, sub mode in 24-31
  std::uint8_t type = 0;             // @4 MAV_TYPE
  std::uint8_t autopilot = 0;        // @5 MAV_AUTOPILOT
  std::uint8_t base_mode = 0;        // @6 MAV_MODE_FLAG (0x80: armed)
  std::uint8_t system_status = 0;    // @7 MAV_STATE
  std::uint8_t mavlink_version = 3;  // @8
  void Pack(std::uint8_t* p) const;
  static Heartbeat Unpack(const MavlinkFrame& f);
};

struct AttitudeQuaternion {  // #31
  static constexpr std::uint32_t kId = 31;
  static constexpr std::size_t kLength = 48;
  std::uint32_t time_boot_ms = 0;                     // @0
  std::array<float, 4> q{1, 0, 0, 0};                 // @4 w, x, y, z: FRD body in NED
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;  // @20 rad/s, FRD
  std::array<float, 4> repr_offset_q{0, 0, 0, 0};     // @32 (extension)
  void Pack(std::uint8_t* p) const;
  static AttitudeQuaternion Unpack(const MavlinkFrame& f);
};

struct CommandLong {  // #76
  static constexpr std::uint32_t kId = 76;
  static constexpr std::size_t kLength = 33;
  std::array<float, 7> param{};       // @0
  std::uint16_t command = 0;          // @28 MAV_CMD
  std::uint8_t target_system = 0;     // @30
  std::uint8_t target_component = 0;  // @31
  std::uint8_t confirmation = 0;      // @32
  void Pack(std::uint8_t* p) const;
  static CommandLong Unpack(const MavlinkFrame& f);
};

struct CommandAck {  // #77
  static constexpr std::uint32_t kId = 77;
  static constexpr std::size_t kLength = 10;
  std::uint16_t command = 0;          // @0
  std::uint8_t result = 0;            // @2 MAV_RESULT
  std::uint8_t progress = 0;          // @3 (extensions from here)
  std::int32_t result_param2 = 0;     // @4
  std::uint8_t target_system = 0;     // @8
  std::uint8_t target_component = 0;  // @9
  void Pack(std::uint8_t* p) const;
  static CommandAck Unpack(const MavlinkFrame& f);
};

// PX4's land detector and VTOL state (common.xml #245): PX4 refuses a
// disarm it has not seen landed, so the companion waits for ON_GROUND.
struct ExtendedSysState {  // #245
  static constexpr std::uint32_t kId = 245;
  static constexpr std::size_t kLength = 2;
  static constexpr std::uint8_t kLandedUndefined = 0, kOnGround = 1, kInAir = 2, kTakeoff = 3, kLanding = 4;
  std::uint8_t vtol_state = 0;    // @0 MAV_VTOL_STATE
  std::uint8_t landed_state = 0;  // @1 MAV_LANDED_STATE
  void Pack(std::uint8_t* p) const;
  static ExtendedSysState Unpack(const MavlinkFrame& f);
};

struct SetAttitudeTarget {  // #82
  static constexpr std::uint32_t kId = 82;
  static constexpr std::size_t kLength = 51;
  std::uint32_t time_boot_ms = 0;                                    // @0
  std::array<float, 4> q{1, 0, 0, 0};                                // @4 w, x, y, z: FRD body in NED
  float body_roll_rate = 0, body_pitch_rate = 0, body_yaw_rate = 0;  // @20
  float thrust = 0;                                                  // @32 normalized [0, 1]
  std::uint8_t target_system = 0;                                    // @36
  std::uint8_t target_component = 0;                                 // @37
  std::uint8_t type_mask = 0;                                        // @38 (7: ignore the body rates)
  std::array<float, 3> thrust_body{};                                // @39 (extension)
  void Pack(std::uint8_t* p) const;
  static SetAttitudeTarget Unpack(const MavlinkFrame& f);
};

struct HighresImu {  // #105
  static constexpr std::uint32_t kId = 105;
  static constexpr std::size_t kLength = 63;
  std::uint64_t time_usec = 0;                                                   // @0
  std::array<float, 3> acc{}, gyro{}, mag{};                                     // @8, @20, @32 (FRD)
  float abs_pressure = 0, diff_pressure = 0, pressure_alt = 0, temperature = 0;  // @44..@56
  std::uint16_t fields_updated = 0;                                              // @60
  std::uint8_t id = 0;                                                           // @62 (extension)
  void Pack(std::uint8_t* p) const;
  static HighresImu Unpack(const MavlinkFrame& f);
};

struct Timesync {  // #111
  static constexpr std::uint32_t kId = 111;
  static constexpr std::size_t kLength = 18;
  std::int64_t tc1 = 0;               // @0 ns; 0 in a request
  std::int64_t ts1 = 0;               // @8 ns
  std::uint8_t target_system = 0;     // @16 (extension)
  std::uint8_t target_component = 0;  // @17
  void Pack(std::uint8_t* p) const;
  static Timesync Unpack(const MavlinkFrame& f);
};

// The signing key given to an autopilot (PX4 takes its key from it; sent
// over a link trusted at setup, USB or a cable on the bench: it carries the
// secret in the clear).
struct SetupSigning {  // #256
  static constexpr std::uint32_t kId = 256;
  static constexpr std::size_t kLength = 42;
  std::uint64_t initial_timestamp = 0;        // @0 signing units (10 us since 2015-01-01)
  std::uint8_t target_system = 0;             // @8
  std::uint8_t target_component = 0;          // @9
  std::array<std::uint8_t, 32> secret_key{};  // @10
  void Pack(std::uint8_t* p) const;
  static SetupSigning Unpack(const MavlinkFrame& f);
};

struct Odometry {  // #331
  static constexpr std::uint32_t kId = 331;
  static constexpr std::size_t kLength = 233;
  static constexpr std::uint8_t kFrameLocalNed = 1, kFrameBodyFrd = 12;
  std::uint64_t time_usec = 0;                                     // @0
  float x = 0, y = 0, z = 0;                                       // @8 m, in frame_id
  std::array<float, 4> q{1, 0, 0, 0};                              // @20 w, x, y, z
  float vx = 0, vy = 0, vz = 0;                                    // @36 m/s, in child_frame_id
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;               // @48 rad/s
  std::array<float, 21> pose_covariance{}, velocity_covariance{};  // @60, @144
  std::uint8_t frame_id = 0;                                       // @228 MAV_FRAME
  std::uint8_t child_frame_id = 0;                                 // @229
  std::uint8_t reset_counter = 0;                                  // @230 (extensions from here)
  std::uint8_t estimator_type = 0;                                 // @231
  std::int8_t quality = 0;                                         // @232 %
  void Pack(std::uint8_t* p) const;
  static Odometry Unpack(const MavlinkFrame& f);
};

// A message's frame: `header` gives seq, sysid and compid (and flags).
template <typename Message>
std::size_t EncodeMessage(const Message& m, MavlinkFrame header, std::span<std::uint8_t, kMavlinkMaxFrame> out) {
  std::array<std::uint8_t, Message::kLength> payload{};
  m.Pack(payload.data());
  header.msgid = Message::kId;
  return EncodeFrame(header, payload, out);
}

}  // namespace fpr::comms
