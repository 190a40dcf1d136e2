#include "fpr/comms/mavlink_messages.h"

#include <algorithm>

namespace fpr::comms {

using wire::Get;
using wire::Put;

namespace {

template <std::size_t N>
void PutArray(std::uint8_t* p, std::size_t offset, const std::array<float, N>& a) {
  for (std::size_t k = 0; k < N; ++k) Put<float>(p, offset + 4 * k, a[k]);
}
template <std::size_t N>
std::array<float, N> GetArray(const std::uint8_t* p, std::size_t offset) {
  std::array<float, N> a{};
  for (std::size_t k = 0; k < N; ++k) a[k] = Get<float>(p, offset + 4 * k);
  return a;
}

}  // namespace

void Heartbeat::Pack(std::uint8_t* p) const {
  Put(p, 0, custom_mode);
  p[4] = type, p[5] = autopilot, p[6] = base_mode, p[7] = system_status, p[8] = mavlink_version;
}
Heartbeat Heartbeat::Unpack(const MavlinkFrame& f) {
  const std::uint8_t* p = f.payload.data();
  return {Get<std::uint32_t>(p, 0), p[4], p[5], p[6], p[7], p[8]};
}

void AttitudeQuaternion::Pack(std::uint8_t* p) const {
  Put(p, 0, time_boot_ms);
  PutArray(p, 4, q);
  Put(p, 20, rollspeed), Put(p, 24, pitchspeed), Put(p, 28, yawspeed);
  PutArray(p, 32, repr_offset_q);
}
AttitudeQuaternion AttitudeQuaternion::Unpack(const MavlinkFrame& f) {
  const std::uint8_t* p = f.payload.data();
  AttitudeQuaternion m;
  m.time_boot_ms = Get<std::uint32_t>(p, 0);
  m.q = GetArray<4>(p, 4);
  m.rollspeed = Get<float>(p, 20), m.pitchspeed = Get<float>(p, 24), m.yawspeed = Get<float>(p, 28);
  m.repr_offset_q = GetArray<4>(p, 32);
  return m;
}

void CommandLong::Pack(std::uint8_t* p) const {
  PutArray(p, 0, param);
  Put(p, 28, command);
  p[30] = target_system, p[31] = target_component, p[32] = confirmation;
}
CommandLong CommandLong::Unpack(const MavlinkFrame& f) {
  const std::uint8_t* p = f.payload.data();
  CommandLong m;
  m.param = GetArray<7>(p, 0);
  m.command = Get<std::uint16_t>(p, 28);
  m.target_system = p[30], m.target_component = p[31], m.confirmation = p[32];
  return m;
}

void CommandAck::Pack(std::uint8_t* p) const {
  Put(p, 0, command);
  p[2] = result, p[3] = progress;
  Put(p, 4, result_param2);
  p[8] = target_system, p[9] = target_component;
}
CommandAck CommandAck::Unpack(const MavlinkFrame& f) {
  const std::uint8_t* p = f.payload.data();
  return {Get<std::uint16_t>(p, 0), p[2], p[3], Get<std::int32_t>(p, 4), p[8], p[9]};
}

void ExtendedSysState::Pack(std::uint8_t* p) const { p[0] = vtol_state, p[1] = landed_state; }
ExtendedSysState ExtendedSysState::Unpack(const MavlinkFrame& f) { return {f.payload[0], f.payload[1]}; }

void SetAttitudeTarget::Pack(std::uint8_t* p) const {
  Put(p, 0, time_boot_ms);
  PutArray(p, 4, q);
  Put(p, 20, body_roll_rate), Put(p, 24, body_pitch_rate), Put(p, 28, body_yaw_rate), Put(p, 32, thrust);
  p[36] = target_system, p[37] = target_component, p[38] = type_mask;
  PutArray(p, 39, thrust_body);
}
SetAttitudeTarget SetAttitudeTarget::Unpack(const MavlinkFrame& f) {
  const std::uint8_t* p = f.payload.data();
  SetAttitudeTarget m;
  m.time_boot_ms = Get<std::uint32_t>(p, 0);
  m.q = GetArray<4>(p, 4);
  m.body_roll_rate = Get<float>(p, 20), m.body_pitch_rate = Get<float>(p, 24), m.body_yaw_rate = Get<float>(p, 28);
  m.thrust = Get<float>(p, 32);
  m.target_system = p[36], m.target_component = p[37], m.type_mask = p[38];
  m.thrust_body = GetArray<3>(p, 39);
  return m;
}

void HighresImu::Pack(std::uint8_t* p) const {
  Put(p, 0, time_usec);
  PutArray(p, 8, acc), PutArray(p, 20, gyro), PutArray(p, 32, mag);
  Put(p, 44, abs_pressure), Put(p, 48, diff_pressure), Put(p, 52, pressure_alt), Put(p, 56, temperature);
  Put(p, 60, fields_updated);
  p[62] = id;
}
HighresImu HighresImu::Unpack(const MavlinkFrame& f) {
  const std::uint8_t* p = f.payload.data();
  HighresImu m;
  m.time_usec = Get<std::uint64_t>(p, 0);
  m.acc = GetArray<3>(p, 8), m.gyro = GetArray<3>(p, 20), m.mag = GetArray<3>(p, 32);
  m.abs_pressure = Get<float>(p, 44), m.diff_pressure = Get<float>(p, 48), m.pressure_alt = Get<float>(p, 52);
  m.temperature = Get<float>(p, 56);
  m.fields_updated = Get<std::uint16_t>(p, 60);
  m.id = p[62];
  return m;
}

void Timesync::Pack(std::uint8_t* p) const {
  Put(p, 0, tc1), Put(p, 8, ts1);
  p[16] = target_system, p[17] = target_component;
}
Timesync Timesync::Unpack(const MavlinkFrame& f) {
  const std::uint8_t* p = f.payload.data();
  return {Get<std::int64_t>(p, 0), Get<std::int64_t>(p, 8), p[16], p[17]};
}

void SetupSigning::Pack(std::uint8_t* p) const {
  Put(p, 0, initial_timestamp);
  p[8] = target_system, p[9] = target_component;
  std::copy(secret_key.begin(), secret_key.end(), p + 10);
}
SetupSigning SetupSigning::Unpack(const MavlinkFrame& f) {
  const std::uint8_t* p = f.payload.data();
  SetupSigning m{Get<std::uint64_t>(p, 0), p[8], p[9], {}};
  std::copy(p + 10, p + 42, m.secret_key.begin());
  return m;
}

void Odometry::Pack(std::uint8_t* p) const {
  Put(p, 0, time_usec);
  Put(p, 8, x), Put(p, 12, y), Put(p, 16, z);
  PutArray(p, 20, q);
  Put(p, 36, vx), Put(p, 40, vy), Put(p, 44, vz);
  Put(p, 48, rollspeed), Put(p, 52, pitchspeed), Put(p, 56, yawspeed);
  PutArray(p, 60, pose_covariance), PutArray(p, 144, velocity_covariance);
  p[228] = frame_id, p[229] = child_frame_id, p[230] = reset_counter, p[231] = estimator_type;
  Put(p, 232, quality);
}
Odometry Odometry::Unpack(const MavlinkFrame& f) {
  const std::uint8_t* p = f.payload.data();
  Odometry m;
  m.time_usec = Get<std::uint64_t>(p, 0);
  m.x = Get<float>(p, 8), m.y = Get<float>(p, 12), m.z = Get<float>(p, 16);
  m.q = GetArray<4>(p, 20);
  m.vx = Get<float>(p, 36), m.vy = Get<float>(p, 40), m.vz = Get<float>(p, 44);
  m.rollspeed = Get<float>(p, 48), m.pitchspeed = Get<float>(p, 52), m.yawspeed = Get<float>(p, 56);
  m.pose_covariance = GetArray<21>(p, 60), m.velocity_covariance = GetArray<21>(p, 144);
  m.frame_id = p[228], m.child_frame_id = p[229], m.reset_counter = p[230], m.estimator_type = p[231];
  m.quality = Get<std::int8_t>(p, 232);
  return m;
}

}  // namespace fpr::comms
