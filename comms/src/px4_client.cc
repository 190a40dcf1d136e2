#include "fpr/comms/px4_client.h"

#include "fpr/comms/link.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fpr::comms {

const char* mav::ResultName(std::uint8_t result) {
  switch (result) {
    case kResultAccepted:
      return "accepted";
    case kResultTemporarilyRejected:
      return "temporarily rejected";
    case kResultDenied:
      return "denied";
    case kResultUnsupported:
      return "unsupported";
    case kResultFailed:
      return "failed";
    case kResultInProgress:
      return "in progress";
    default:
      return "unknown result";
  }
}

const char* ToString(CommandStatus::State s) {
  switch (s) {
    case CommandStatus::State::kNone:
      return "none";
    case CommandStatus::State::kPending:
      return "pending";
    case CommandStatus::State::kAccepted:
      return "accepted";
    case CommandStatus::State::kRejected:
      return "rejected";
    case CommandStatus::State::kTimedOut:
      return "timed out";
  }
  return "?";
}

// Half a turn about x: NED <-> NWU and FRD <-> FLU are the same map.
Eigen::Vector3d FluFromFrd(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }
Eigen::Vector3d FrdFromFlu(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }
// q_OB = q_F q_NED_FRD q_F^-1 with q_F = (0, 1, 0, 0): (w, x, -y, -z).
Eigen::Quaterniond OurAttitudeFromPx4(const Eigen::Quaterniond& q) { return {q.w(), q.x(), -q.y(), -q.z()}; }
Eigen::Quaterniond Px4AttitudeFromOurs(const Eigen::Quaterniond& q) { return {q.w(), q.x(), -q.y(), -q.z()}; }

namespace {

// A PX4 quaternion (w, x, y, z: FRD in NED) as q_OB, when it is one. PX4
// sends unit quaternions; a zero, NaN or far-from-unit one (a corrupted
// frame whose CRC still matched, a stranger's frame) is no attitude. Eigen's
// normalized() returns a zero quaternion unchanged, which reads as the
// identity: found by the MAVLink fuzz target.
std::optional<Eigen::Quaterniond> AttitudeFromPx4(const std::array<float, 4>& q) {
  const Eigen::Quaterniond q_px4(q[0], q[1], q[2], q[3]);
  const double norm = q_px4.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-3) return std::nullopt;
  return OurAttitudeFromPx4(q_px4.normalized());
}

// A u64 of microseconds on the autopilot's clock in ns: saturated, as
// 1000 x a value past 9.2e15 us (292 years) would overflow.
TimeNs RemoteNsFromUs(std::uint64_t us) {
  constexpr std::uint64_t kMaxUs = static_cast<std::uint64_t>(std::numeric_limits<TimeNs>::max() / 1000);
  return static_cast<TimeNs>(std::min(us, kMaxUs)) * 1000;
}

}  // namespace

Px4Client::Px4Client(const Px4ClientConfig& config, Sink sink)
    : config_(config),
      sink_(std::move(sink)),
      writer_(config.own_sysid, config.own_compid, config.signing_key, config.signing_link_id),
      parser_([this](const MavlinkFrame& f) { OnFrame(f); }) {
  if (config_.signing_key) verifier_.emplace(*config_.signing_key);
  intervals_[0].message = AttitudeQuaternion::kId;
  intervals_[0].rate_hz = config_.attitude_rate_hz;
  intervals_[1].message = HighresImu::kId;
  intervals_[1].rate_hz = config_.imu_rate_hz;
  intervals_[2].message = Odometry::kId;
  intervals_[2].rate_hz = config_.odometry_rate_hz;
  intervals_[3].message = ExtendedSysState::kId;
  intervals_[3].rate_hz = config_.extended_state_rate_hz;
}

bool Px4Client::streams_configured() const {
  for (const IntervalRequest& r : intervals_) {
    if (r.status.state != CommandStatus::State::kAccepted) return false;
  }
  return true;
}

void Px4Client::Event(TimeNs t, const std::string& what) {
  if (on_event_) on_event_(t, what);
}

template <typename Message>
void Px4Client::Send(const Message& m, TimeNs now_ns) {
  ++counters_.frames_out;
  sink_(writer_.Encode(m, now_ns + config_.unix_minus_monotonic_ns));
}

int Px4Client::HandleBytes(std::span<const std::uint8_t> bytes, TimeNs now_ns) {
  now_ns_ = now_ns;
  autopilot_frames_ = 0;
  parser_.Feed(bytes);
  return autopilot_frames_;
}

int Px4Client::HandleDatagram(std::span<const std::uint8_t> bytes, TimeNs now_ns) {
  const int n = HandleBytes(bytes, now_ns);
  parser_.EndOfDatagram();
  return n;
}

int PumpLink(Link& link, Px4Client& px4, std::span<std::uint8_t> buffer, TimeNs now_ns,
             const std::function<void(const std::string&)>& on_peer) {
  int datagrams = 0;
  const bool learns = link.LearnsPeer();
  for (std::size_t got; (got = link.Read(buffer)) > 0;) {
    ++datagrams;
    const std::span<const std::uint8_t> bytes(buffer.data(), got);
    if (!learns) {
      px4.HandleBytes(bytes, now_ns);  // a UART's byte stream, or a fixed peer
      continue;
    }
    // A live peer's unsigned link is not open to others (Link::Admits).
    if (!link.Admits(now_ns, px4.signing(), px4.config().heartbeat_timeout_ns)) continue;
    if (px4.HandleDatagram(bytes, now_ns) > 0) {
      if (const std::optional<std::string> change =
              link.Vouch(now_ns, px4.signing(), px4.config().heartbeat_timeout_ns)) {
        if (on_peer) on_peer(*change);
      }
    }
  }
  return datagrams;
}

void Px4Client::OnFrame(const MavlinkFrame& f) {
  if (verifier_) {
    const SignatureCheck check = verifier_->Check(f, SigningTimestamp(now_ns_ + config_.unix_minus_monotonic_ns));
    if (check != SignatureCheck::kAccepted) return;  // counted by the verifier
  }
  ++counters_.frames_in;
  if (f.sysid != config_.autopilot_sysid || f.compid != config_.autopilot_compid) {
    // Another component of our system (a camera, a gimbal) or another
    // vehicle on a shared radio: not the autopilot we fly with.
    ++counters_.wrong_system;
    return;
  }
  ++autopilot_frames_;
  switch (f.msgid) {
    case Heartbeat::kId:
      OnHeartbeat(f);
      break;
    case AttitudeQuaternion::kId: {
      const AttitudeQuaternion a = AttitudeQuaternion::Unpack(f);
      AttitudeSample s;
      s.t_ns = StampOf(static_cast<TimeNs>(a.time_boot_ms) * 1'000'000, &s.time_mapped);
      const std::optional<Eigen::Quaterniond> q_OB = AttitudeFromPx4(a.q);
      s.w_B = FluFromFrd(Eigen::Vector3d(a.rollspeed, a.pitchspeed, a.yawspeed));
      if (!q_OB || !s.w_B.allFinite()) {
        ++counters_.unused_messages;
        return;
      }
      s.q_OB = *q_OB;
      ++counters_.attitude_in;
      attitude_ = s;
      if (on_attitude_) on_attitude_(s);
      break;
    }
    case HighresImu::kId: {
      const HighresImu m = HighresImu::Unpack(f);
      ImuSample s;
      s.t_ns = StampOf(RemoteNsFromUs(m.time_usec), &s.time_mapped);
      s.w_B = FluFromFrd(Eigen::Vector3d(m.gyro[0], m.gyro[1], m.gyro[2]));
      s.a_B = FluFromFrd(Eigen::Vector3d(m.acc[0], m.acc[1], m.acc[2]));
      if (!s.w_B.allFinite() || !s.a_B.allFinite()) {
        ++counters_.unused_messages;
        return;
      }
      ++counters_.imu_in;
      imu_ = s;
      if (on_imu_) on_imu_(s);
      break;
    }
    case Timesync::kId:
      OnTimesync(f);
      break;
    case Odometry::kId:
      OnOdometry(f);
      break;
    case CommandAck::kId:
      OnAck(f);
      break;
    case ExtendedSysState::kId: {
      const ExtendedSysState e = ExtendedSysState::Unpack(f);
      ++counters_.extended_state_in;
      if (e.landed_state != status_.landed_state) {
        static constexpr const char* kNames[] = {"undefined", "on the ground", "in the air", "taking off", "landing"};
        Event(now_ns_,
              std::string("autopilot's land detector: ") + (e.landed_state < 5 ? kNames[e.landed_state] : "unknown"));
      }
      status_.landed_state = e.landed_state;
      break;
    }
    default:
      ++counters_.unused_messages;
  }
}

TimeNs Px4Client::StampOf(TimeNs remote_ns, bool* mapped) const {
  *mapped = clock_.converged();
  return *mapped ? clock_.ToLocal(remote_ns) : now_ns_;
}

void Px4Client::OnHeartbeat(const MavlinkFrame& f) {
  const Heartbeat h = Heartbeat::Unpack(f);
  if (h.type == mav::kTypeGcs) {
    ++counters_.wrong_system;
    return;
  }
  ++counters_.heartbeats_in;
  const bool was_connected = status_.connected;
  const bool was_armed = status_.armed;
  const std::uint8_t was_mode = status_.main_mode();
  status_.heard = true;
  status_.connected = true;
  status_.last_heartbeat_ns = now_ns_;
  status_.armed = (h.base_mode & mav::kModeFlagArmed) != 0;
  status_.custom_mode = h.custom_mode;
  status_.system_status = h.system_status;
  if (!was_connected) Event(now_ns_, "autopilot heard (sysid " + std::to_string(f.sysid) + ")");
  if (was_armed != status_.armed) Event(now_ns_, status_.armed ? "autopilot armed" : "autopilot disarmed");
  if (!was_connected || was_mode != status_.main_mode()) {
    Event(now_ns_,
          "autopilot main mode " + std::to_string(status_.main_mode()) + (status_.offboard() ? " (offboard)" : ""));
  }
  RequestNextInterval(now_ns_);
}

void Px4Client::OnOdometry(const MavlinkFrame& f) {
  const Odometry o = Odometry::Unpack(f);
  ++counters_.odometry_in;
  const Eigen::Vector3d v(o.vx, o.vy, o.vz);
  if (!v.allFinite()) {
    ++counters_.no_velocity;  // PX4 sends NaN while it has no velocity estimate
    return;
  }
  VelocitySample s;
  s.t_ns = StampOf(RemoteNsFromUs(o.time_usec), &s.time_mapped);
  if (o.child_frame_id == Odometry::kFrameBodyFrd) {
    s.v_WB_B = FluFromFrd(v);
  } else {
    // Older firmware: the velocity in the local frame; into the body with
    // the message's own attitude.
    const std::optional<Eigen::Quaterniond> q_OB = AttitudeFromPx4(o.q);
    if (!q_OB) {
      ++counters_.no_velocity;
      return;
    }
    s.v_WB_B = q_OB->conjugate() * FluFromFrd(v);
  }
  velocity_ = s;
  if (on_velocity_) on_velocity_(s);
}

void Px4Client::OnTimesync(const MavlinkFrame& f) {
  const Timesync t = Timesync::Unpack(f);
  ++counters_.timesync_in;
  if (t.tc1 == 0) {
    // PX4's own request: answer with our clock, its stamp echoed.
    Timesync reply;
    reply.tc1 = now_ns_;
    reply.ts1 = t.ts1;
    reply.target_system = f.sysid;
    reply.target_component = f.compid;
    Send(reply, now_ns_);
    return;
  }
  // An answer to one of ours (ts1 is the stamp we sent; an answer to
  // someone else's request on a shared link would not be in our past).
  if (t.ts1 > now_ns_ || t.ts1 < now_ns_ - kNsPerSecond) return;
  clock_.AddRoundTrip(t.ts1, t.tc1, now_ns_);
}

void Px4Client::OnAck(const MavlinkFrame& f) {
  const CommandAck a = CommandAck::Unpack(f);
  for (Pending& p : pending_) {
    if (!p.active || p.command.command != a.command) continue;
    if (a.result == mav::kResultInProgress) {
      p.sent_ns = now_ns_;  // it works on it: wait again before resending
      return;
    }
    p.active = false;
    // PX4 accepts an arm or disarm once it has switched: armed from the ACK
    // as well, not a heartbeat (1 Hz) later.
    if (a.command == mav::kCmdArmDisarm && a.result == mav::kResultAccepted && status_.connected) {
      const bool arm = p.command.param[0] == 1.0f;
      if (arm != status_.armed)
        Event(now_ns_, arm ? "autopilot armed (COMMAND_ACK)" : "autopilot disarmed (COMMAND_ACK)");
      status_.armed = arm;
    }
    p.status->result = a.result;
    p.status->state =
        a.result == mav::kResultAccepted ? CommandStatus::State::kAccepted : CommandStatus::State::kRejected;
    Event(now_ns_, "command " + std::to_string(a.command) + " " + mav::ResultName(a.result));
    return;
  }
}

void Px4Client::ProvisionSigning(TimeNs now_ns, const SigningKey& key) {
  SetupSigning m;
  m.target_system = config_.autopilot_sysid;
  m.target_component = config_.autopilot_compid;
  m.secret_key = key;
  m.initial_timestamp = SigningTimestamp(now_ns + config_.unix_minus_monotonic_ns);
  for (int k = 0; k < 3; ++k) Send(m, now_ns);  // signed with the old key, if any
  config_.signing_key = key;
  writer_.SetKey(key);
  verifier_.emplace(key);
}

void Px4Client::SendCommand(TimeNs now_ns, const CommandLong& c, CommandStatus* status) {
  Pending* slot = nullptr;
  for (Pending& p : pending_) {
    if (p.active && p.command.command == c.command) slot = &p;  // a newer one replaces it
  }
  for (Pending& p : pending_) {
    if (slot == nullptr && !p.active) slot = &p;
  }
  if (slot == nullptr) slot = &pending_[0];  // never with four kinds of command
  *slot = {c, status, now_ns, true};
  slot->command.target_system = config_.autopilot_sysid;
  slot->command.target_component = config_.autopilot_compid;
  slot->command.confirmation = 0;
  *status = {CommandStatus::State::kPending, 0, 1};
  Send(slot->command, now_ns);
}

void Px4Client::RequestNextInterval(TimeNs now_ns) {
  if (!status_.heard) return;
  for (IntervalRequest& r : intervals_) {
    if (r.status.state == CommandStatus::State::kPending) return;  // one at a time
    if (r.status.state != CommandStatus::State::kNone) continue;
    CommandLong c;
    c.command = mav::kCmdSetMessageInterval;
    c.param[0] = static_cast<float>(r.message);
    c.param[1] = r.rate_hz > 0 ? static_cast<float>(std::round(1e6 / r.rate_hz)) : -1.0f;  // -1: stop it
    SendCommand(now_ns, c, &r.status);
    return;
  }
}

void Px4Client::Tick(TimeNs now_ns) {
  now_ns_ = now_ns;
  if (!heartbeat_sent_ || now_ns - last_heartbeat_sent_ns_ >= config_.heartbeat_period_ns) {
    Heartbeat h;
    h.type = mav::kTypeOnboardController;
    h.autopilot = mav::kAutopilotInvalid;
    h.system_status = mav::kStateActive;
    Send(h, now_ns);
    heartbeat_sent_ = true;
    last_heartbeat_sent_ns_ = now_ns;
  }
  if (status_.connected && now_ns - status_.last_heartbeat_ns > config_.heartbeat_timeout_ns) {
    status_.connected = false;
    ++counters_.link_losses;
    Event(now_ns, "autopilot lost: no heartbeat for " +
                      std::to_string((now_ns - status_.last_heartbeat_ns) / 1'000'000) + " ms");
  }
  const TimeNs sync_period = clock_.converged() ? config_.timesync_period_ns : config_.timesync_fast_period_ns;
  if (status_.heard && (!timesync_sent_ || now_ns - last_timesync_sent_ns_ >= sync_period)) {
    Timesync t;
    t.tc1 = 0;
    t.ts1 = now_ns;
    t.target_system = config_.autopilot_sysid;
    t.target_component = config_.autopilot_compid;
    Send(t, now_ns);
    timesync_sent_ = true;
    last_timesync_sent_ns_ = now_ns;
  }
  RequestNextInterval(now_ns);
  for (Pending& p : pending_) {
    if (!p.active || now_ns - p.sent_ns < config_.command_timeout_ns) continue;
    if (p.status->tries > config_.command_retries) {
      p.active = false;
      p.status->state = CommandStatus::State::kTimedOut;
      Event(now_ns, "command " + std::to_string(p.command.command) + " timed out after " +
                        std::to_string(p.status->tries) + " tries");
      continue;
    }
    ++p.status->tries;
    ++p.command.confirmation;  // the command protocol: a resend says so
    p.sent_ns = now_ns;
    Send(p.command, now_ns);
  }
}

void Px4Client::SendSetpoint(TimeNs now_ns, const Eigen::Quaterniond& q_OB, double thrust) {
  const Eigen::Quaterniond q = Px4AttitudeFromOurs(q_OB.normalized());
  SetAttitudeTarget s;
  s.time_boot_ms = static_cast<std::uint32_t>(now_ns / 1'000'000);
  s.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  s.thrust = static_cast<float>(std::isfinite(thrust) ? std::clamp(thrust, 0.0, 1.0) : 0.0);
  s.target_system = config_.autopilot_sysid;
  s.target_component = config_.autopilot_compid;
  s.type_mask = mav::kAttitudeTypeMaskIgnoreRates;
  ++counters_.setpoints;
  Send(s, now_ns);
}

void Px4Client::RequestArm(TimeNs now_ns) {
  CommandLong c;
  c.command = mav::kCmdArmDisarm;
  c.param[0] = 1;
  SendCommand(now_ns, c, &arm_);
}

void Px4Client::RequestDisarm(TimeNs now_ns) {
  CommandLong c;
  c.command = mav::kCmdArmDisarm;
  c.param[0] = 0;
  SendCommand(now_ns, c, &arm_);
}

void Px4Client::RequestKill(TimeNs now_ns) {
  CommandLong c;
  c.command = mav::kCmdArmDisarm;
  c.param[0] = 0;
  c.param[1] = mav::kForceDisarmMagic;  // disarm even in flight
  SendCommand(now_ns, c, &arm_);
}

void Px4Client::RequestOffboard(TimeNs now_ns) {
  CommandLong c;
  c.command = mav::kCmdDoSetMode;
  c.param[0] = mav::kModeFlagCustom;
  c.param[1] = mav::kPx4MainModeOffboard;
  SendCommand(now_ns, c, &mode_);
}

}  // namespace fpr::comms
