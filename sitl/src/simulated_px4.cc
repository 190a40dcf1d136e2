#include "fpr/sitl/simulated_px4.h"

#include <algorithm>
#include <cmath>

#include "fpr/common/pose.h"
#include "fpr/comms/px4_client.h"
#include "fpr/model/robot_model.h"

namespace fpr::sitl {

namespace {
namespace mav = comms::mav;
constexpr std::uint8_t kTypeQuadrotor = 2;
constexpr std::uint8_t kStateStandby = 3;
constexpr std::uint8_t kMainPosctl = 3, kMainAuto = 4, kSubAutoLand = 6;
constexpr std::uint32_t kStreamIds[4] = {comms::AttitudeQuaternion::kId, comms::HighresImu::kId, comms::Odometry::kId,
                                         comms::ExtendedSysState::kId};
TimeNs IntervalOf(double hz) { return hz > 0 ? NsFromSeconds(1.0 / hz) : 0; }
std::array<float, 4> Floats(const Eigen::Quaterniond& q) {
  return {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
}
}  // namespace

SimulatedPx4::SimulatedPx4(const SimulatedPx4Config& config, const control::ThrustCurve& curve, Sink sink)
    : config_(config),
      curve_(curve),
      sink_(std::move(sink)),
      writer_(config.sysid, config.compid, config.signing_key),
      parser_([this](const comms::MavlinkFrame& f) { OnFrame(f); }) {
  if (config_.signing_key) verifier_.emplace(*config_.signing_key);
  const double defaults[4] = {config.default_attitude_hz, config.default_imu_hz, config.default_odometry_hz,
                              config.default_extended_state_hz};
  for (int k = 0; k < 4; ++k) {
    streams_[static_cast<std::size_t>(k)].id = kStreamIds[k];
    streams_[static_cast<std::size_t>(k)].default_ns = streams_[static_cast<std::size_t>(k)].interval_ns =
        IntervalOf(defaults[k]);
  }
  main_mode_ = kMainPosctl;
}

TimeNs SimulatedPx4::BootNs(TimeNs t_ns) const {
  return t_ns + static_cast<TimeNs>(std::llround(static_cast<double>(t_ns) * config_.clock_drift_ppm * 1e-6));
}

bool SimulatedPx4::offboard() const { return main_mode_ == mav::kPx4MainModeOffboard; }
bool SimulatedPx4::landing() const { return main_mode_ == kMainAuto && sub_mode_ == kSubAutoLand; }

void SimulatedPx4::Event(const std::string& what) {
  if (on_event_) on_event_(now_ns_, what);
}

template <typename Message>
void SimulatedPx4::Send(const Message& m) {
  ++counters_.frames_out;
  sink_(writer_.Encode(m, now_ns_ + config_.unix_minus_sim_ns));
}

void SimulatedPx4::SendHeartbeat() {
  comms::Heartbeat h;
  h.type = kTypeQuadrotor;
  h.autopilot = mav::kAutopilotPx4;
  h.base_mode = static_cast<std::uint8_t>(mav::kModeFlagCustom | (armed_ ? mav::kModeFlagArmed : 0));
  h.custom_mode = (static_cast<std::uint32_t>(main_mode_) << 16) | (static_cast<std::uint32_t>(sub_mode_) << 24);
  h.system_status = armed_ ? mav::kStateActive : kStateStandby;
  Send(h);
  last_heartbeat_ns_ = now_ns_;
  heartbeat_due_ = false;
}

void SimulatedPx4::SetMode(std::uint8_t main, std::uint8_t sub, const std::string& why) {
  if (main == main_mode_ && sub == sub_mode_) return;
  main_mode_ = main;
  sub_mode_ = sub;
  heartbeat_due_ = true;  // PX4 publishes its new state at once
  Event("mode " + std::to_string(main) + "." + std::to_string(sub) + ": " + why);
}

void SimulatedPx4::SetArmed(bool armed, const std::string& why) {
  if (armed == armed_) return;
  armed_ = armed;
  heartbeat_due_ = true;
  if (armed) {
    armed_at_ns_ = now_ns_;
    airborne_since_arm_ = false;
    ++counters_.arms;
  } else {
    still_since_ns_ = landed_at_ns_ = -1;
    // PX4 disarmed in a failsafe mode returns to its default mode.
    if (landing()) SetMode(kMainPosctl, 0, "disarmed");
  }
  Event(std::string(armed ? "armed" : "disarmed") + ": " + why);
}

bool SimulatedPx4::Streaming() const {
  // More than 2 Hz over the last second: three setpoints within it, the
  // last one fresh (PX4's offboard signal check).
  if (setpoints_seen_ < 3) return false;
  return now_ns_ - setpoint_times_[2] <= kNsPerSecond &&
         now_ns_ - setpoint_times_[0] <= NsFromSeconds(config_.offboard_loss_timeout_s);
}

void SimulatedPx4::Ack(std::uint16_t command, std::uint8_t result) {
  comms::CommandAck a;
  a.command = command;
  a.result = result;
  if (result != mav::kResultAccepted) ++counters_.commands_rejected;
  Send(a);
}

void SimulatedPx4::HandleBytes(std::span<const std::uint8_t> bytes, TimeNs t_ns) {
  now_ns_ = t_ns;
  parser_.Feed(bytes);
}

void SimulatedPx4::OnFrame(const comms::MavlinkFrame& f) {
  if (verifier_ && verifier_->Check(f, comms::SigningTimestamp(now_ns_ + config_.unix_minus_sim_ns)) !=
                       comms::SignatureCheck::kAccepted) {
    return;  // counted by the verifier
  }
  ++counters_.frames_in;
  switch (f.msgid) {
    case comms::SetupSigning::kId: {
      // PX4 takes its key from SETUP_SIGNING addressed to it: unsigned while
      // it has none (a link trusted at setup), else signed with the key it
      // has (checked above: a stranger cannot replace it).
      const comms::SetupSigning m = comms::SetupSigning::Unpack(f);
      if (m.target_system != config_.sysid) return;
      if (verifier_ && config_.signing_key == m.secret_key) return;  // the same key again
      config_.signing_key = m.secret_key;
      writer_.SetKey(m.secret_key);
      verifier_.emplace(m.secret_key);
      ++counters_.signing_setups;
      Event("signing key set by SETUP_SIGNING: every frame signed and checked from now on");
      return;
    }
    case comms::Timesync::kId: {
      const comms::Timesync t = comms::Timesync::Unpack(f);
      if (t.tc1 != 0) return;  // an answer: PX4 sends no requests here
      comms::Timesync r;
      r.tc1 = BootNs(now_ns_);
      r.ts1 = t.ts1;
      r.target_system = f.sysid;
      r.target_component = f.compid;
      ++counters_.timesync_answered;
      Send(r);
      return;
    }
    case comms::SetAttitudeTarget::kId: {
      const comms::SetAttitudeTarget s = comms::SetAttitudeTarget::Unpack(f);
      if (s.target_system != config_.sysid && s.target_system != 0) {
        ++counters_.wrong_target;
        return;
      }
      if (s.type_mask != mav::kAttitudeTypeMaskIgnoreRates) ++counters_.bad_type_mask;
      const Eigen::Quaterniond q(s.q[0], s.q[1], s.q[2], s.q[3]);
      if (!q.coeffs().allFinite() || q.norm() < 0.5 || !std::isfinite(s.thrust)) return;  // PX4 ignores it
      ++counters_.setpoints;
      if (offboard()) ++counters_.setpoints_flown;
      setpoint_.q_OB = comms::OurAttitudeFromPx4(q.normalized());
      setpoint_.thrust = std::clamp(static_cast<double>(s.thrust), 0.0, 1.0);
      has_setpoint_ = true;
      setpoint_times_ = {now_ns_, setpoint_times_[0], setpoint_times_[1]};
      ++setpoints_seen_;
      if (on_setpoint_) on_setpoint_(now_ns_, setpoint_);
      return;
    }
    case comms::CommandLong::kId: {
      const comms::CommandLong c = comms::CommandLong::Unpack(f);
      if (c.target_system != config_.sysid && c.target_system != 0) {
        ++counters_.wrong_target;
        return;
      }
      ++counters_.commands;
      OnCommand(c);
      return;
    }
    default:
      return;  // heartbeats and the rest: nothing to do
  }
}

void SimulatedPx4::OnCommand(const comms::CommandLong& c) {
  switch (c.command) {
    case mav::kCmdArmDisarm: {
      if (c.param[0] == 1.0f) {
        // PX4 arms only in a mode whose requirements hold: without a local
        // position POSCTL does not (ModeChecks: "No valid local position
        // estimate"), and OFFBOARD does only on a running setpoint stream.
        if (!armed_ && !config_.has_local_position && !(offboard() && Streaming())) {
          Event("arming denied: no valid local position estimate for main mode " + std::to_string(main_mode_));
          Ack(c.command, mav::kResultDenied);
          return;
        }
        SetArmed(true, "commanded");
        Ack(c.command, mav::kResultAccepted);
        return;
      }
      const bool forced = c.param[1] == mav::kForceDisarmMagic;
      // PX4 refuses a disarm unless forced or its land detector says
      // landed (Commander::disarm: "Disarming denied: not landed").
      if (armed_ && !forced && !landed_) {
        Event("disarming denied: not landed");
        Ack(c.command, mav::kResultDenied);
        return;
      }
      if (forced && armed_) ++counters_.kills;
      SetArmed(false, forced ? "forced (kill)" : "commanded");
      Ack(c.command, mav::kResultAccepted);
      return;
    }
    case mav::kCmdDoSetMode: {
      const auto main = static_cast<std::uint8_t>(std::lround(c.param[1]));
      const auto sub = static_cast<std::uint8_t>(std::lround(c.param[2]));
      if (main == mav::kPx4MainModeOffboard) {
        if (!Streaming()) {
          Ack(c.command, mav::kResultTemporarilyRejected);  // no setpoint stream yet
          return;
        }
        if (!offboard()) ++counters_.offboard_entered;
        SetMode(main, 0, "commanded");
      } else {
        SetMode(main, sub, "commanded");
      }
      Ack(c.command, mav::kResultAccepted);
      return;
    }
    case mav::kCmdSetMessageInterval: {
      const auto id = static_cast<std::uint32_t>(std::lround(c.param[0]));
      for (Stream& s : streams_) {
        if (s.id != id) continue;
        const double us = c.param[1];
        s.interval_ns = us < 0 ? 0 : us == 0 ? s.default_ns : static_cast<TimeNs>(std::llround(us * 1000.0));
        s.next_ns = now_ns_;
        Ack(c.command, mav::kResultAccepted);
        return;
      }
      Ack(c.command, mav::kResultUnsupported);  // a message this vehicle does not stream
      return;
    }
    default:
      Ack(c.command, mav::kResultUnsupported);
      return;
  }
}

void SimulatedPx4::Tick(TimeNs t_ns, const VehicleReading& r) {
  now_ns_ = t_ns;
  const double dt = last_tick_ns_ < 0 ? 0.0 : SecondsFromNs(t_ns - last_tick_ns_);
  last_tick_ns_ = t_ns;
  // The offboard-loss failsafe (COM_OF_LOSS_T, then land).
  if (offboard() && !armed_ &&
      (!has_setpoint_ || t_ns - setpoint_times_[0] > NsFromSeconds(config_.offboard_loss_timeout_s))) {
    SetMode(kMainPosctl, 0, "offboard signal lost while disarmed");  // no failsafe on the ground
  }
  if (offboard() && (!has_setpoint_ || t_ns - setpoint_times_[0] > NsFromSeconds(config_.offboard_loss_timeout_s))) {
    ++counters_.offboard_lost;
    const Eigen::Vector3d rpy = RollPitchYawFromRotation(r.q_OB.toRotationMatrix());
    land_yaw_ = rpy.z();
    hover_thrust_n_ = curve_.Newtons(setpoint_.thrust);
    land_integral_ = 0;
    SetMode(kMainAuto, kSubAutoLand, "offboard signal lost (COM_OF_LOSS_T)");
  }
  // COM_DISARM_PRFLT: armed and never in the air since.
  if (armed_ && !airborne_since_arm_ && config_.preflight_disarm_s > 0 &&
      t_ns - armed_at_ns_ > NsFromSeconds(config_.preflight_disarm_s)) {
    ++counters_.auto_disarms;
    SetArmed(false, "no take-off within COM_DISARM_PRFLT");
  }
  // What the attitude controller flies.
  if (offboard() && has_setpoint_) {
    command_ = setpoint_;
  } else if (landing() && armed_) {
    // Descend: the vertical speed error through P and I on the hover thrust.
    const double e = -config_.land_speed_m_s - r.v_up;
    land_integral_ = std::clamp(land_integral_ + e * dt, -model::kGravity, model::kGravity);
    const double accel = 2.0 * e + 1.0 * land_integral_;
    const double thrust_n = std::max(0.0, hover_thrust_n_ * (1.0 + accel / model::kGravity));
    command_.q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(land_yaw_, Eigen::Vector3d::UnitZ()));
    command_.thrust = curve_.Normalized(thrust_n);
    // The land detector: no vertical motion for a second while the
    // controller asks for a quarter less than hover (it wants down and
    // something holds it) is a touchdown; COM_DISARM_LAND after it, the
    // motors stop.
    const bool still = std::abs(r.v_up) < 0.1 && thrust_n < 0.75 * hover_thrust_n_;
    if (!still) still_since_ns_ = landed_at_ns_ = -1;
    if (still && still_since_ns_ < 0) still_since_ns_ = t_ns;
    if (still && landed_at_ns_ < 0 && t_ns - still_since_ns_ >= kNsPerSecond) {
      landed_at_ns_ = t_ns;
      Event("landed");
    }
    if (armed_ && landed_at_ns_ >= 0 && t_ns - landed_at_ns_ >= NsFromSeconds(config_.disarm_after_land_s)) {
      ++counters_.auto_disarms;
      SetArmed(false, "landed (COM_DISARM_LAND)");
    }
  } else {
    // Armed outside OFFBOARD and without a stick: level at idle.
    const Eigen::Vector3d rpy = RollPitchYawFromRotation(r.q_OB.toRotationMatrix());
    command_.q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()));
    command_.thrust = 0;
  }
  // The land detector (any mode): disarmed is landed; armed, thrust above
  // idle or vertical motion is in the air; idle thrust and no vertical
  // motion for land_trigger_s is landed again (the AUTO.LAND one above says
  // so too).
  if (!armed_) {
    landed_ = true;
    maybe_landed_since_ns_ = -1;
  } else if (landed_at_ns_ >= 0) {
    landed_ = true;  // AUTO.LAND's touchdown
  } else if (command_.thrust > config_.idle_thrust || std::abs(r.v_up) >= 0.1) {
    if (landed_) Event("in the air (land detector)");
    landed_ = false;
    airborne_since_arm_ = true;
    maybe_landed_since_ns_ = -1;
  } else if (!landed_) {
    if (maybe_landed_since_ns_ < 0) maybe_landed_since_ns_ = t_ns;
    if (t_ns - maybe_landed_since_ns_ >= NsFromSeconds(config_.land_trigger_s)) {
      landed_ = true;
      Event("landed (land detector)");
    }
  }
  if (heartbeat_due_ || last_heartbeat_ns_ < 0 || t_ns - last_heartbeat_ns_ >= kNsPerSecond) SendHeartbeat();
  // The streams due, in PX4's frames, stamped on its boot clock.
  const TimeNs boot = BootNs(t_ns);
  const Eigen::Quaterniond q = comms::Px4AttitudeFromOurs(r.q_OB);
  const Eigen::Vector3d w = comms::FrdFromFlu(r.w_B);
  for (Stream& s : streams_) {
    if (s.interval_ns <= 0 || t_ns < s.next_ns) continue;
    s.next_ns = std::max(s.next_ns + s.interval_ns, t_ns - s.interval_ns / 2);
    if (s.id == comms::AttitudeQuaternion::kId) {
      comms::AttitudeQuaternion a;
      a.time_boot_ms = static_cast<std::uint32_t>(boot / 1'000'000);
      a.q = Floats(q);
      a.rollspeed = static_cast<float>(w.x());
      a.pitchspeed = static_cast<float>(w.y());
      a.yawspeed = static_cast<float>(w.z());
      ++counters_.attitude_out;
      Send(a);
    } else if (s.id == comms::HighresImu::kId) {
      comms::HighresImu m;
      m.time_usec = static_cast<std::uint64_t>(boot / 1000);
      const Eigen::Vector3d f = comms::FrdFromFlu(r.f_B);
      m.acc = {static_cast<float>(f.x()), static_cast<float>(f.y()), static_cast<float>(f.z())};
      m.gyro = {static_cast<float>(w.x()), static_cast<float>(w.y()), static_cast<float>(w.z())};
      m.fields_updated = 0x3F;  // accelerometer and gyro
      ++counters_.imu_out;
      Send(m);
    } else if (s.id == comms::ExtendedSysState::kId) {
      comms::ExtendedSysState e;
      e.landed_state = landed_ ? comms::ExtendedSysState::kOnGround : comms::ExtendedSysState::kInAir;
      Send(e);
    } else {
      comms::Odometry o;
      o.time_usec = static_cast<std::uint64_t>(boot / 1000);
      o.frame_id = comms::Odometry::kFrameLocalNed;
      o.child_frame_id = comms::Odometry::kFrameBodyFrd;
      // No position source: NaN, as PX4 sends what it does not estimate.
      o.x = o.y = o.z = std::nanf("");
      o.q = Floats(q);
      const Eigen::Vector3d v = comms::FrdFromFlu(r.v_WB_B);
      o.vx = static_cast<float>(v.x());
      o.vy = static_cast<float>(v.y());
      o.vz = static_cast<float>(v.z());
      o.rollspeed = static_cast<float>(w.x());
      o.pitchspeed = static_cast<float>(w.y());
      o.yawspeed = static_cast<float>(w.z());
      o.quality = 100;
      ++counters_.odometry_out;
      Send(o);
    }
  }
}

}  // namespace fpr::sitl
