#include "fpr/onboard/flight_supervisor.h"

#include <cstdio>

namespace fpr::onboard {

const char* ToString(FlightState s) {
  switch (s) {
    case FlightState::kConnecting:
      return "connecting";
    case FlightState::kConnected:
      return "connected";
    case FlightState::kReady:
      return "ready";
    case FlightState::kArming:
      return "arming";
    case FlightState::kStarting:
      return "starting";
    case FlightState::kFlying:
      return "flying";
    case FlightState::kLanding:
      return "landing";
    case FlightState::kDisarmed:
      return "disarmed";
    case FlightState::kAutopilotFailsafe:
      return "autopilot-failsafe";
  }
  return "unknown";
}

bool CountsAsReady(FlightState s) {
  return s == FlightState::kReady || s == FlightState::kArming || s == FlightState::kStarting;
}

bool IsStarting(FlightState s) {
  return s == FlightState::kArming || s == FlightState::kStarting || s == FlightState::kFlying;
}

bool IsAirborne(FlightState s) {
  return s == FlightState::kFlying || s == FlightState::kLanding || s == FlightState::kAutopilotFailsafe;
}

FlightSupervisor::FlightSupervisor(const SupervisorConfig& config, TransitionFn on_transition)
    : config_(config), on_transition_(std::move(on_transition)) {}

void FlightSupervisor::Go(TimeNs t, FlightState to, const std::string& reason) {
  const FlightState from = state_;
  state_ = to;
  reason_ = reason;
  since_ns_ = t;
  if (on_transition_) on_transition_(t, from, to, reason);
}

void FlightSupervisor::Refuse(TimeNs t_ns, const std::string& why) {
  reason_ = why;
  last_refusal_ = why;
  last_refusal_ns_ = t_ns;
  if (on_transition_) on_transition_(t_ns, state_, state_, why);
}

// An action counts only in the state it was meant for, and only for a
// bounded time (an arm waits arm_window_s in ready, the rest act at the next
// step): one given in any other state is dropped at once and the operator
// told why. Kept, a stale arm was obeyed 7-8 s later when the autopilots came
// up, which nobody had asked for then.
void FlightSupervisor::OnAction(TimeNs t_ns, control::OperatorAction action) {
  const std::string state = ToString(state_);
  switch (action) {
    case control::OperatorAction::kArm:
      if (state_ == FlightState::kReady) {
        arm_requested_ = true;
      } else if (state_ == FlightState::kArming || state_ == FlightState::kStarting || state_ == FlightState::kFlying) {
        Refuse(t_ns, "arm ignored: already " + state);
      } else {
        Refuse(t_ns,
               "arm refused: this drone is " + state + " (" + reason_ + "), not ready; dropped, arm again when ready");
      }
      break;
    case control::OperatorAction::kLand:
      if (state_ == FlightState::kArming || state_ == FlightState::kStarting || state_ == FlightState::kFlying) {
        land_requested_ = true;
      } else if (state_ != FlightState::kLanding) {
        Refuse(t_ns, "land ignored: this drone is " + state + ", not in the air");
      }
      break;
    case control::OperatorAction::kKill:
      kill_requested_ = true;
      break;
    case control::OperatorAction::kAllowRejoin:
      rejoin_allowed_ = true;
      if (on_transition_) on_transition_(t_ns, state_, state_, "the operator allows this drone to rejoin");
      break;
    case control::OperatorAction::kHold:
      break;  // the reference's business (fpr-teleop holds its reference)
  }
}

void FlightSupervisor::RequestShutdown(TimeNs t_ns) {
  if (shutdown_) return;
  shutdown_ = true;
  if (on_transition_) on_transition_(t_ns, state_, state_, "shutdown asked (signal)");
}

std::string FlightSupervisor::Missing(const SupervisorInputs& in) const {
  std::string m;
  const auto add = [&](const std::string& what) { m += (m.empty() ? "waiting for " : ", ") + what; };
  if (!in.autopilot_connected) {
    add(in.autopilot_heartbeat ? "the autopilot's clock (TIMESYNC round trips; its heartbeat is heard)"
                               : "the autopilot's heartbeat");
  }
  if (!in.has_frame) {
    add("camera frames (none yet)");
  } else if (SecondsFromNs(in.t_ns - in.last_frame_ns) > config_.frame_timeout_s) {
    char text[64];
    std::snprintf(text, sizeof text, "camera frames (stalled: none for %.1f s)",
                  SecondsFromNs(in.t_ns - in.last_frame_ns));
    add(text);
  }
  if (!in.marker_tracking) add("the marker");
  if (m.empty()) {
    if (!in.filter_converged) add("the filter to converge");
    if (!in.peers_fresh) add("every peer's zeta");
  }
  return m;
}

SupervisorOutputs FlightSupervisor::Step(const SupervisorInputs& in) {
  SupervisorOutputs out;
  const TimeNs t = in.t_ns;
  const double in_state_s = SecondsFromNs(t - since_ns_);
  const bool camera_ok = in.has_frame && SecondsFromNs(t - in.last_frame_ns) <= config_.frame_timeout_s;
  const bool connected = in.autopilot_connected && camera_ok && in.marker_tracking;
  const bool ready = connected && in.filter_converged && in.peers_fresh;

  // The operator's kill, whatever the state: motors off.
  if (kill_requested_) {
    kill_requested_ = false;
    if (in.armed || state_ == FlightState::kArming || state_ == FlightState::kStarting || IsAirborne(state_)) {
      out.request_kill = true;
      Go(t, FlightState::kDisarmed, "killed by the operator");
      return out;
    }
    Refuse(t, "kill: the motors are not running (" + std::string(ToString(state_)) + ")");
  }

  switch (state_) {
    case FlightState::kConnecting:
      if (connected) {
        Go(t, FlightState::kConnected, "autopilot heard, frames coming, marker tracked");
      } else {
        Wait(Missing(in));
      }
      break;
    case FlightState::kConnected:
      if (!connected) {
        Go(t, FlightState::kConnecting, Missing(in));
      } else if (ready) {
        Go(t, FlightState::kReady, "filter converged, every peer fresh");
      } else {
        Wait(Missing(in));
      }
      break;
    case FlightState::kReady:
      if (ready) unready_since_ns_ = -1;
      if (!ready && unready_since_ns_ < 0) unready_since_ns_ = t;
      if (!ready && (arm_requested_ || arm_asked_ns_ >= 0)) {
        // An arm is for a ready drone: not kept until it is ready again.
        arm_requested_ = false;
        arm_asked_ns_ = -1;
        Refuse(t, "arm refused: this drone is not ready now (" + Missing(in) + "); dropped");
      }
      if (!ready && SecondsFromNs(t - unready_since_ns_) >= config_.ready_grace_s) {
        unready_since_ns_ = -1;
        Go(t, connected ? FlightState::kConnected : FlightState::kConnecting, Missing(in));
      } else if (!ready) {
        Wait(Missing(in));
      } else if (arm_requested_ || arm_asked_ns_ >= 0) {
        if (arm_requested_) arm_asked_ns_ = t;
        arm_requested_ = false;
        std::string refused;
        if (config_.dry_run) {
          refused = "dry run: the operator's arm is not obeyed";
        } else if (in.peer_airborne && !rejoin_allowed_) {
          refused = "arm refused: the robot is in the air; a restarted drone rejoins only when the operator allows it";
        } else if (in.drones_ready < in.drones && SecondsFromNs(t - arm_asked_ns_) >= config_.arm_window_s) {
          refused =
              "arm refused: " + std::to_string(in.drones_ready) + " of " + std::to_string(in.drones) + " drones ready";
        }
        if (!refused.empty()) {
          arm_asked_ns_ = -1;
          Refuse(t, refused);
        } else if (in.drones_ready >= in.drones) {
          arm_asked_ns_ = -1;
          motors_asked_ = false;
          Go(t, FlightState::kArming, "the operator armed");
        } else {
          Wait("arm pending: " + std::to_string(in.drones_ready) + " of " + std::to_string(in.drones) +
               " drones ready");
        }
      }
      break;
    // PX4's order without a position estimate (docs/flight.md): the
    // companion flies with no local position (no motion capture), and PX4
    // arms only in a mode whose requirements hold (commander ModeChecks:
    // POSCTL wants a local position, STAB a stick). OFFBOARD with attitude
    // setpoints wants only the attitude and the offboard signal
    // (OffboardChecks), so the drone streams, enters OFFBOARD disarmed, and
    // arms in it.
    case FlightState::kArming:
      out.stream = true;  // idle setpoints: PX4 engages OFFBOARD only on a running stream
      if (!in.autopilot_connected || land_requested_ || shutdown_) {
        out.request_disarm = in.armed;
        Go(t, FlightState::kReady,
           !in.autopilot_connected ? "autopilot lost while arming" : "arming cancelled by the operator");
      } else if (in.offboard && in.drones_starting >= in.drones) {
        motors_asked_ = false;
        Go(t, FlightState::kStarting, "OFFBOARD engaged");
      } else if (in_state_s > config_.start_timeout_s) {
        Go(t, FlightState::kReady,
           in.drones_starting < in.drones ? "not every drone began the start (" + std::to_string(in.drones_starting) +
                                                " of " + std::to_string(in.drones) + "): not armed"
                                          : std::string("OFFBOARD not engaged within the start timeout: not armed"));
      } else if (in.drones_starting < in.drones) {
        Wait("armed by the operator: waiting for every drone to begin (" + std::to_string(in.drones_starting) + " of " +
             std::to_string(in.drones) + ")");
      } else if (in_state_s >= config_.arm_stream_s &&
                 (offboard_asked_ns_ < 0 || SecondsFromNs(t - offboard_asked_ns_) >= 1.0)) {
        // Asked once the stream has run arm_stream_s, then again each
        // second (PX4 refuses it until it has seen the stream).
        out.request_offboard = true;
        offboard_asked_ns_ = t;
        Wait("streaming: OFFBOARD asked");
      }
      break;
    case FlightState::kStarting:
      out.stream = true;
      if (!in.autopilot_connected || !in.offboard || land_requested_ || shutdown_ || in.drones_starting < in.drones) {
        out.request_disarm = in.armed && in.autopilot_connected;
        Go(t, FlightState::kReady,
           !in.autopilot_connected          ? "autopilot lost while starting"
           : !in.offboard                   ? "PX4 left OFFBOARD before the take-off: not armed"
           : in.drones_starting < in.drones ? "a drone left the start: not armed"
                                            : "start cancelled by the operator");
      } else if (in.armed) {
        offboard_asked_ns_ = -1;
        Go(t, FlightState::kFlying, "armed in OFFBOARD");
      } else if (in_state_s > config_.start_timeout_s) {
        offboard_asked_ns_ = -1;
        Go(t, FlightState::kReady, "the autopilot did not arm within the start timeout");
      } else if (!motors_asked_) {
        out.request_arm = true;  // once: the client resends until its ACK
        motors_asked_ = true;
      }
      break;
    case FlightState::kFlying: {
      out.stream = true;
      out.use_agent = true;
      const double peers_silent_s = SecondsFromNs(t - in.peers_heard_ns);
      const double operator_silent_s = in.has_operator ? SecondsFromNs(t - in.last_operator_ns) : in_state_s;
      char text[128];
      if (!in.autopilot_connected) {
        Go(t, FlightState::kAutopilotFailsafe, "autopilot link lost in flight: PX4's own failsafe flies");
      } else if (!in.armed) {
        Go(t, FlightState::kDisarmed, "disarmed by the autopilot in flight");
      } else if (!in.offboard) {
        Go(t, FlightState::kAutopilotFailsafe, "PX4 left OFFBOARD (RC takeover or its failsafe): not commanding");
      } else if (land_requested_ || shutdown_) {
        out.agent_land = true;
        Go(t, FlightState::kLanding, shutdown_ ? "shutdown asked: landing first" : "the operator's land");
      } else if (in.agent_failsafe) {
        Go(t, FlightState::kLanding, "the agent's failsafe (vision lost beyond its hold, or a peer's failsafe)");
      } else if (peers_silent_s > config_.peer_land_after_s) {
        out.agent_land = true;
        std::snprintf(text, sizeof text, "peers silent for %.1f s: landing", peers_silent_s);
        Go(t, FlightState::kLanding, text);
      } else if (operator_silent_s > config_.operator_land_after_s) {
        out.agent_land = true;
        std::snprintf(text, sizeof text, "the operator silent for %.1f s: landing", operator_silent_s);
        Go(t, FlightState::kLanding, text);
      }
      break;
    }
    case FlightState::kLanding:
      out.stream = true;
      out.use_agent = true;
      if (!in.autopilot_connected) {
        Go(t, FlightState::kAutopilotFailsafe, "autopilot link lost while landing: PX4's own failsafe flies");
      } else if (!in.armed) {
        Go(t, FlightState::kDisarmed, in.agent_landed ? "touched down and disarmed" : "disarmed by the autopilot");
      } else if (!in.offboard && !in.agent_landed) {
        Go(t, FlightState::kAutopilotFailsafe, "PX4 left OFFBOARD while landing: not commanding");
      } else if (in.agent_landed && !in.autopilot_landed) {
        // PX4 refuses a disarm it has not seen landed (Commander::disarm:
        // "Disarming denied: not landed"), and one at hover thrust would
        // drop the robot: idle setpoints until its land detector agrees.
        Wait("touched down: waiting for PX4's land detector (EXTENDED_SYS_STATE)");
      } else if (in.agent_landed) {
        // Asked once a second: the client resends within each request.
        if (disarm_asked_ns_ < 0 || SecondsFromNs(t - disarm_asked_ns_) >= 1.0) {
          out.request_disarm = true;
          disarm_asked_ns_ = t;
        }
      }
      break;
    case FlightState::kAutopilotFailsafe:
      if (in.autopilot_connected && !in.armed) Go(t, FlightState::kDisarmed, "disarmed after PX4's failsafe");
      break;
    case FlightState::kDisarmed:
      break;
  }
  // A land or an arm is for the step it came before: what this state did not
  // take is not kept for a later one.
  land_requested_ = false;
  arm_requested_ = false;
  if (shutdown_) {
    const bool idle = state_ == FlightState::kConnecting || state_ == FlightState::kConnected ||
                      state_ == FlightState::kReady || state_ == FlightState::kDisarmed;
    // In PX4's failsafe we cannot help and it does not need us.
    done_ = (idle && !in.armed) || state_ == FlightState::kAutopilotFailsafe || !in.autopilot_connected;
  }
  return out;
}

}  // namespace fpr::onboard
