// PX4 as fpr-drone meets it, played by the simulator: the MAVLink 2 side of
// one simulated vehicle (SITL). It speaks what comms::Px4Client expects of a
// real PX4 and applies PX4's rules (PROTOCOLS.md "PX4 offboard attitude
// control"), the same rules as the node-mavlink stand-in of the offboard
// tests (tests/comms/px4_standin.js), here on the simulated vehicle's state:
// - HEARTBEAT at 1 Hz and at each change: MAV_TYPE_QUADROTOR, MAV_AUTOPILOT_PX4,
//   the armed bit, PX4's custom main and sub mode;
// - ATTITUDE_QUATERNION (attitude and body rates: the gyro), HIGHRES_IMU and
//   ODOMETRY (body velocity, child frame BODY_FRD) at the rates
//   SET_MESSAGE_INTERVAL asks for (PX4's onboard-link defaults before), in
//   NED / FRD, stamped on its boot clock;
// - TIMESYNC answered with its boot clock;
// - COMMAND_LONG with COMMAND_ACK: arm; disarm, denied in flight unless at
//   idle thrust or forced (21196, the kill); DO_SET_MODE to OFFBOARD only
//   on a running setpoint stream (more than 2 Hz over the last second, else
//   TEMPORARILY_REJECTED); SET_MESSAGE_INTERVAL; anything else UNSUPPORTED;
// - SET_ATTITUDE_TARGET (type_mask 7) flown in OFFBOARD;
// - the offboard-loss failsafe: a setpoint older than COM_OF_LOSS_T leaves
//   OFFBOARD for AUTO.LAND. Without a position estimate (no GPS, no motion
//   capture: the FPR lab's case) PX4 lands as "descend": level, its yaw
//   held, the thrust closing on MPC_LAND_SPEED about its hover-thrust
//   estimate (here the last OFFBOARD thrust). Its land detector (low thrust,
//   no vertical motion) disarms COM_DISARM_LAND after touchdown;
// - armed and never in OFFBOARD for COM_DISARM_PRFLT: disarmed (PX4's
//   preflight auto-disarm);
// - signing: with a key, everything sent is signed and every frame received
//   must carry a right, fresh signature (unsigned ones are dropped, counted).
//
// Our code because PX4's commander and MAVLink module are not a library;
// their behaviour is what is reproduced, not their structure. Frames
// convert here once, with comms' functions (Px4AttitudeFromOurs,
// FrdFromFlu): the vehicle's state comes in in our frames (O_i
// north-west-up, B forward-left-up). Time comes in as arguments (the
// simulation's clock is the boot clock); bytes in through HandleBytes, out
// through the sink.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "fpr/common/time.h"
#include "fpr/comms/mavlink_frame.h"
#include "fpr/comms/mavlink_messages.h"
#include "fpr/comms/mavlink_signing.h"
#include "fpr/control/thrust_command.h"

namespace fpr::sitl {

struct SimulatedPx4Config {
  std::uint8_t sysid = 1;  // MAV_SYS_ID
  std::uint8_t compid = 1;
  double offboard_loss_timeout_s = 1.0;  // COM_OF_LOSS_T
  double land_speed_m_s = 0.7;           // MPC_LAND_SPEED
  double disarm_after_land_s = 2.0;      // COM_DISARM_LAND
  double preflight_disarm_s = 10.0;      // COM_DISARM_PRFLT; <= 0: never
  // Its land detector (PX4's LNDMC): armed, at or below this thrust and
  // without vertical motion for land_trigger_s is landed; a disarm is
  // refused unless landed (or forced), as PX4's Commander::disarm refuses.
  double idle_thrust = 0.15;
  double land_trigger_s = 1.0;
  // Whether it has a local position estimate. None (the default: this
  // toolkit flies without motion capture): it arms only in OFFBOARD, the one
  // mode it may then arm in without a stick (PX4's mode requirements).
  bool has_local_position = false;
  // Its boot clock: boot = (1 + drift) * t (the simulation's time), as a
  // crystal that runs fast; TIMESYNC must map it.
  double clock_drift_ppm = 0;
  // PX4's default rates on an onboard link, before any SET_MESSAGE_INTERVAL (Hz; 0: off).
  double default_attitude_hz = 50, default_imu_hz = 50, default_odometry_hz = 0, default_extended_state_hz = 1;
  std::optional<comms::SigningKey> signing_key;
  TimeNs unix_minus_sim_ns = 0;  // the signing clock is Unix time
};

// The vehicle as its own sensors and estimator see it, in our frames, at one
// autopilot step.
struct VehicleReading {
  Eigen::Quaterniond q_OB = Eigen::Quaterniond::Identity();  // the attitude estimate in O_i
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();             // the gyro, rad/s
  Eigen::Vector3d f_B = Eigen::Vector3d::Zero();             // the accelerometer's specific force, m/s^2
  Eigen::Vector3d v_WB_B = Eigen::Vector3d::Zero();          // the velocity estimate in B, m/s
  double v_up = 0;                                           // its vertical speed (up), m/s
};

struct SimulatedPx4Counters {
  long frames_in = 0;          // accepted (signature checked when signing)
  long wrong_target = 0;       // a command or setpoint for another system
  long setpoints = 0;          // SET_ATTITUDE_TARGET received
  long setpoints_flown = 0;    // ... in OFFBOARD
  long bad_type_mask = 0;      // not 7 (attitude + thrust)
  long commands = 0;           // COMMAND_LONG received
  long commands_rejected = 0;  // answered with anything but ACCEPTED
  long offboard_entered = 0;
  long offboard_lost = 0;  // the failsafe taken
  long auto_disarms = 0;   // after landing, or preflight
  long arms = 0;
  long kills = 0;
  long signing_setups = 0;  // keys taken from SETUP_SIGNING
  long timesync_answered = 0;
  long frames_out = 0;
  long attitude_out = 0, imu_out = 0, odometry_out = 0;
};

class SimulatedPx4 {
 public:
  using Sink = std::function<void(std::span<const std::uint8_t>)>;
  SimulatedPx4(const SimulatedPx4Config& config, const control::ThrustCurve& curve, Sink sink);

  // Bytes from the companion, received at t (the simulation's clock).
  void HandleBytes(std::span<const std::uint8_t> bytes, TimeNs t_ns);
  // One autopilot step at t: the failsafes, the land controller, the
  // heartbeat and the streams due (of `reading`).
  void Tick(TimeNs t_ns, const VehicleReading& reading);

  bool armed() const { return armed_; }
  std::uint8_t main_mode() const { return main_mode_; }
  std::uint8_t sub_mode() const { return sub_mode_; }
  bool offboard() const;
  bool landing() const;                    // the failsafe's AUTO.LAND
  bool landed() const { return landed_; }  // its land detector
  // What its attitude controller flies now (meaningful when armed): the
  // OFFBOARD setpoint, the land controller's, or level at idle otherwise.
  const control::AutopilotCommand& command() const { return command_; }
  const SimulatedPx4Counters& counters() const { return counters_; }
  const comms::ParserCounters& parser_counters() const { return parser_.counters(); }
  const comms::SigningCounters* signing_counters() const { return verifier_ ? &verifier_->counters() : nullptr; }
  // The events (armed, mode changes, failsafes, with their reasons), oldest first.
  using EventFn = std::function<void(TimeNs, const std::string&)>;
  void on_event(EventFn f) { on_event_ = std::move(f); }
  // Each setpoint received (whatever the mode), with its arrival time.
  void on_setpoint(std::function<void(TimeNs, const control::AutopilotCommand&)> f) { on_setpoint_ = std::move(f); }
  TimeNs BootNs(TimeNs t_ns) const;

 private:
  template <typename Message>
  void Send(const Message& m);
  void OnFrame(const comms::MavlinkFrame& f);
  void OnCommand(const comms::CommandLong& c);
  void Ack(std::uint16_t command, std::uint8_t result);
  void SendHeartbeat();
  void SetMode(std::uint8_t main, std::uint8_t sub, const std::string& why);
  void SetArmed(bool armed, const std::string& why);
  bool Streaming() const;  // PX4's rule to enter OFFBOARD
  void Event(const std::string& what);

  SimulatedPx4Config config_;
  control::ThrustCurve curve_;
  Sink sink_;
  comms::FrameWriter writer_;
  comms::MavlinkParser parser_;
  std::optional<comms::SignatureVerifier> verifier_;
  TimeNs now_ns_ = 0;
  bool armed_ = false;
  std::uint8_t main_mode_ = 3, sub_mode_ = 0;  // POSCTL, as PX4 boots with an RC-less setup
  TimeNs armed_at_ns_ = 0;
  bool airborne_since_arm_ = false;         // its land detector said in the air since the arm
  std::array<TimeNs, 3> setpoint_times_{};  // the last three, newest first
  long setpoints_seen_ = 0;
  bool has_setpoint_ = false;
  control::AutopilotCommand setpoint_, command_;
  // The streams: ATTITUDE_QUATERNION, HIGHRES_IMU, ODOMETRY.
  struct Stream {
    std::uint32_t id = 0;
    TimeNs interval_ns = 0;  // 0: off
    TimeNs default_ns = 0;
    TimeNs next_ns = 0;
  };
  std::array<Stream, 4> streams_{};
  bool landed_ = true;  // its land detector
  TimeNs maybe_landed_since_ns_ = -1;
  TimeNs last_heartbeat_ns_ = -1;
  bool heartbeat_due_ = true;
  // The land controller and detector.
  double hover_thrust_n_ = 0;
  double land_integral_ = 0;
  double land_yaw_ = 0;
  TimeNs still_since_ns_ = -1, landed_at_ns_ = -1;
  TimeNs last_tick_ns_ = -1;
  SimulatedPx4Counters counters_;
  EventFn on_event_;
  std::function<void(TimeNs, const control::AutopilotCommand&)> on_setpoint_;
};

}  // namespace fpr::sitl
