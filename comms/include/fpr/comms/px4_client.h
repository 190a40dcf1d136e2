// A PX4 offboard client over MAVLink 2, as a companion computer is to PX4
// (PROTOCOLS.md "PX4 offboard attitude control"):
// - its own HEARTBEAT at 1 Hz (MAV_TYPE_ONBOARD_CONTROLLER, component 191);
// - PX4's HEARTBEAT watched: connected, the armed bit, the custom main mode
//   (OFFBOARD is main mode 6), lost after heartbeat_timeout;
// - SET_MESSAGE_INTERVAL for the attitude (ATTITUDE_QUATERNION, which
//   carries the body rates: the estimator's gyro), HIGHRES_IMU and ODOMETRY
//   (PX4's velocity estimate, which the agent takes as v_WB_B) at the rates
//   the estimator needs, once PX4 is heard, one after the other (an ACK
//   names only the command, so two requests in flight would be ambiguous);
// - TIMESYNC round trips mapping PX4's boot clock onto ours (ClockMapping),
//   and answers to PX4's own TIMESYNC requests;
// - SET_ATTITUDE_TARGET with type_mask 7 (attitude + thrust, no body rates);
//   PX4 engages OFFBOARD only on a stream that is already running, so the
//   caller streams before RequestOffboard;
// - arm, disarm, kill and the OFFBOARD mode through COMMAND_LONG, resent
//   (confirmation + 1) until COMMAND_ACK or the retries run out;
// - MAVLink 2 signing of everything sent, and every frame received checked
//   against the key (unsigned or badly signed frames dropped, counted), when
//   a key is configured.
//
// Frames convert here, once: PX4's local NED / body FRD become our level
// frame O_i / body B, both z up. O_i is NED turned half a turn about north
// (north-west-up), B is FRD turned half a turn about forward (forward-left-
// up), so that vectors map as (x, -y, -z) and quaternions as (w, x, -y, -z);
// the yaw in O_i is minus PX4's heading. O_i's yaw origin is the autopilot's
// own: eq. 30 needs only the yaw difference. Thrust is PX4's normalized
// thrust (the robot file's thrust model converts newtons in control:: so
// that the simulated PX4 takes the same numbers).
//
// Time comes in as arguments (the monotonic clock of the program); bytes
// in through HandleBytes, out through the sink. No allocation after
// construction except the event strings.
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
#include "fpr/comms/clock_mapping.h"
#include "fpr/comms/mavlink_frame.h"
#include "fpr/comms/mavlink_messages.h"
#include "fpr/comms/mavlink_signing.h"

namespace fpr::comms {

// MAVLink constants used here (message_definitions v1.0 common.xml, PX4's custom modes).
namespace mav {
inline constexpr std::uint8_t kTypeGcs = 6, kTypeOnboardController = 18;
inline constexpr std::uint8_t kAutopilotInvalid = 8, kAutopilotPx4 = 12;
inline constexpr std::uint8_t kCompAutopilot = 1, kCompOnboardComputer = 191;
inline constexpr std::uint8_t kModeFlagArmed = 0x80, kModeFlagCustom = 0x01;
inline constexpr std::uint8_t kStateActive = 4;
inline constexpr std::uint16_t kCmdArmDisarm = 400, kCmdDoSetMode = 176, kCmdSetMessageInterval = 511;
inline constexpr float kForceDisarmMagic = 21196.0f;
inline constexpr std::uint8_t kPx4MainModeOffboard = 6;
inline constexpr std::uint8_t kResultAccepted = 0, kResultTemporarilyRejected = 1, kResultDenied = 2,
                              kResultUnsupported = 3, kResultFailed = 4, kResultInProgress = 5;
inline constexpr std::uint8_t kAttitudeTypeMaskIgnoreRates = 7;
const char* ResultName(std::uint8_t result);
}  // namespace mav

// PX4 frames <-> ours (see the header comment).
Eigen::Vector3d FluFromFrd(const Eigen::Vector3d& v_frd);  // also NWU from NED
Eigen::Vector3d FrdFromFlu(const Eigen::Vector3d& v_flu);
Eigen::Quaterniond OurAttitudeFromPx4(const Eigen::Quaterniond& q_ned_frd);  // q_OB
Eigen::Quaterniond Px4AttitudeFromOurs(const Eigen::Quaterniond& q_OB);

struct Px4ClientConfig {
  std::uint8_t autopilot_sysid = 1;  // PX4's MAV_SYS_ID
  std::uint8_t autopilot_compid = mav::kCompAutopilot;
  std::uint8_t own_sysid = 1;  // a companion shares its vehicle's system id
  std::uint8_t own_compid = mav::kCompOnboardComputer;
  double attitude_rate_hz = 250;      // ATTITUDE_QUATERNION: attitude and the gyro
  double imu_rate_hz = 50;            // HIGHRES_IMU (accelerometer)
  double odometry_rate_hz = 50;       // ODOMETRY (the body velocity of PX4's estimator)
  double extended_state_rate_hz = 5;  // EXTENDED_SYS_STATE (PX4's land detector)
  TimeNs heartbeat_period_ns = kNsPerSecond;
  TimeNs heartbeat_timeout_ns = 1'500'000'000;   // PX4 sends at 1 Hz: 1.5 periods
  TimeNs command_timeout_ns = 500'000'000;       // per try
  int command_retries = 3;                       // tries after the first
  TimeNs timesync_fast_period_ns = 100'000'000;  // until the clock is mapped
  TimeNs timesync_period_ns = kNsPerSecond;
  // Signing: the key (none: unsigned, and unsigned frames accepted), the
  // link id we sign with, and the local Unix time at monotonic zero (the
  // signing clock is Unix time; core code reads no clock).
  std::optional<SigningKey> signing_key;
  std::uint8_t signing_link_id = 0;
  TimeNs unix_minus_monotonic_ns = 0;
};

// One ATTITUDE_QUATERNION in our frames, stamped on our clock.
struct AttitudeSample {
  TimeNs t_ns = 0;  // local (mapped); the arrival time while the clock is unmapped
  bool time_mapped = false;
  Eigen::Quaterniond q_OB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();  // rad/s
};
struct ImuSample {
  TimeNs t_ns = 0;
  bool time_mapped = false;
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_B = Eigen::Vector3d::Zero();  // specific force, m/s^2
};

// PX4's velocity estimate (ODOMETRY) as our body velocity v_WB_B (FLU).
struct VelocitySample {
  TimeNs t_ns = 0;
  bool time_mapped = false;
  Eigen::Vector3d v_WB_B = Eigen::Vector3d::Zero();
};

struct AutopilotStatus {
  bool heard = false;      // a heartbeat ever
  bool connected = false;  // a heartbeat within heartbeat_timeout
  TimeNs last_heartbeat_ns = 0;
  bool armed = false;
  std::uint32_t custom_mode = 0;
  std::uint8_t main_mode() const { return static_cast<std::uint8_t>((custom_mode >> 16) & 0xFF); }
  bool offboard() const { return main_mode() == mav::kPx4MainModeOffboard; }
  std::uint8_t system_status = 0;
  // PX4's land detector (EXTENDED_SYS_STATE's MAV_LANDED_STATE; 0 until heard).
  std::uint8_t landed_state = 0;
  bool landed() const { return landed_state == ExtendedSysState::kOnGround; }
};

// A command's fate, the last one of each kind.
struct CommandStatus {
  enum class State { kNone, kPending, kAccepted, kRejected, kTimedOut } state = State::kNone;
  std::uint8_t result = 0;  // MAV_RESULT of the ACK
  int tries = 0;
};
const char* ToString(CommandStatus::State s);

struct Px4ClientCounters {
  long frames_in = 0;
  long frames_out = 0;
  long wrong_system = 0;     // from another system or component than ours: ignored
  long unused_messages = 0;  // ours to ignore (e.g. STATUSTEXT we do not decode)
  long setpoints = 0;
  long heartbeats_in = 0;
  long attitude_in = 0, imu_in = 0, odometry_in = 0, extended_state_in = 0;
  long no_velocity = 0;  // ODOMETRY without a velocity (NaN: PX4 has no estimate)
  long timesync_in = 0;
  long link_losses = 0;
};

class Px4Client {
 public:
  using Sink = std::function<void(std::span<const std::uint8_t>)>;
  using EventFn = std::function<void(TimeNs, const std::string&)>;
  // `sink` sends a frame's bytes; the optional callbacks see each sample and
  // each event (connected, lost, armed, mode, command results).
  Px4Client(const Px4ClientConfig& config, Sink sink);

  void on_attitude(std::function<void(const AttitudeSample&)> f) { on_attitude_ = std::move(f); }
  void on_imu(std::function<void(const ImuSample&)> f) { on_imu_ = std::move(f); }
  void on_velocity(std::function<void(const VelocitySample&)> f) { on_velocity_ = std::move(f); }
  void on_event(EventFn f) { on_event_ = std::move(f); }

  // Bytes from the link, received at now_ns. Returns how many frames of them
  // were the autopilot's: CRC checked, signature accepted when there is a
  // key, from autopilot_sysid / autopilot_compid (the evidence a udp:// link
  // learns its peer from: PumpLink).
  int HandleBytes(std::span<const std::uint8_t> bytes, TimeNs now_ns);
  // One datagram, whole: a frame it leaves unfinished is dropped at its end.
  int HandleDatagram(std::span<const std::uint8_t> bytes, TimeNs now_ns);
  // Whether frames are checked against a signing key.
  bool signing() const { return verifier_.has_value(); }
  // Heartbeat, time sync, message intervals, command retries, link watch.
  void Tick(TimeNs now_ns);

  // One attitude + normalized thrust setpoint in our frames (q_OB, thrust
  // in [0, 1]; clamped), sent now.
  void SendSetpoint(TimeNs now_ns, const Eigen::Quaterniond& q_OB, double thrust);

  void RequestArm(TimeNs now_ns);
  void RequestDisarm(TimeNs now_ns);
  // Disarms in flight (the motors stop; the robot falls): the operator's kill.
  void RequestKill(TimeNs now_ns);
  void RequestOffboard(TimeNs now_ns);
  // Gives the autopilot `key` with SETUP_SIGNING (three times: it has no
  // answer) and signs and checks every frame with it from then on. The
  // secret crosses the link in the clear: provision over a link trusted at
  // setup (USB, a bench cable), as PX4 expects (fpr-keys mavlink-setup).
  void ProvisionSigning(TimeNs now_ns, const SigningKey& key);

  const Px4ClientConfig& config() const { return config_; }
  const AutopilotStatus& status() const { return status_; }
  const CommandStatus& arm_status() const { return arm_; }
  const CommandStatus& mode_status() const { return mode_; }
  const ClockMapping& clock() const { return clock_; }
  const std::optional<AttitudeSample>& last_attitude() const { return attitude_; }
  const std::optional<ImuSample>& last_imu() const { return imu_; }
  const std::optional<VelocitySample>& last_velocity() const { return velocity_; }
  // Whether PX4 answered the SET_MESSAGE_INTERVAL requests (all three done).
  bool streams_configured() const;
  const Px4ClientCounters& counters() const { return counters_; }
  const ParserCounters& parser_counters() const { return parser_.counters(); }
  const SigningCounters* signing_counters() const { return verifier_ ? &verifier_->counters() : nullptr; }

 private:
  struct Pending {
    CommandLong command;
    CommandStatus* status = nullptr;
    TimeNs sent_ns = 0;
    bool active = false;
  };
  void OnFrame(const MavlinkFrame& f);
  void OnHeartbeat(const MavlinkFrame& f);
  void OnTimesync(const MavlinkFrame& f);
  void OnAck(const MavlinkFrame& f);
  void SendCommand(TimeNs now_ns, const CommandLong& c, CommandStatus* status);
  void RequestNextInterval(TimeNs now_ns);
  void OnOdometry(const MavlinkFrame& f);
  template <typename Message>
  void Send(const Message& m, TimeNs now_ns);
  void Event(TimeNs t, const std::string& what);
  TimeNs StampOf(TimeNs remote_ns, bool* mapped) const;

  Px4ClientConfig config_;
  Sink sink_;
  FrameWriter writer_;
  std::function<void(const AttitudeSample&)> on_attitude_;
  std::function<void(const ImuSample&)> on_imu_;
  std::function<void(const VelocitySample&)> on_velocity_;
  EventFn on_event_;
  MavlinkParser parser_;
  std::optional<SignatureVerifier> verifier_;
  ClockMapping clock_;
  AutopilotStatus status_;
  CommandStatus arm_, mode_;
  struct IntervalRequest {
    std::uint32_t message = 0;
    double rate_hz = 0;
    CommandStatus status;
  };
  std::array<IntervalRequest, 4> intervals_{};
  std::array<Pending, 4> pending_{};
  std::optional<AttitudeSample> attitude_;
  std::optional<ImuSample> imu_;
  std::optional<VelocitySample> velocity_;
  Px4ClientCounters counters_;
  TimeNs now_ns_ = 0;         // the time of the bytes being handled
  int autopilot_frames_ = 0;  // of the bytes being handled
  TimeNs last_heartbeat_sent_ns_ = 0;
  bool heartbeat_sent_ = false;
  TimeNs last_timesync_sent_ns_ = 0;
  bool timesync_sent_ = false;
};

class Link;
// Reads every datagram (or byte run) waiting on `link` into `px4` at now_ns,
// and keeps the link's peer to the autopilot (Link::Vouch): only a frame
// that passed the CRC, the signature when px4 has a key, and came from the
// configured system makes its sender the peer, and an unsigned link keeps a
// live peer for heartbeat_timeout_ns against any other sender, whose
// datagrams are then not even parsed. `on_peer` gets each change's line to
// log. Returns the number of datagrams read.
int PumpLink(Link& link, Px4Client& px4, std::span<std::uint8_t> buffer, TimeNs now_ns,
             const std::function<void(const std::string&)>& on_peer = {});

}  // namespace fpr::comms
