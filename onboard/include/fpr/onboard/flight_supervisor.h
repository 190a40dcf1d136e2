// The flight of one quadrotor as a state machine the operator drives and the
// drone can always leave towards safety (DESIGN.md section 8):
//
//   connecting -> connected -> ready -> arming -> starting -> flying -> landing -> disarmed
//        autopilot heard,   filter     operator's  OFFBOARD    armed in   operator, a loss,
//        frames coming,     converged, arm, all n  engaged     OFFBOARD   the failsafe; disarmed
//        marker tracked     peers      ready;      (disarmed); (arm       when PX4 says landed
//                           fresh      streaming,  arm asked   ACKed)
//                                      OFFBOARD asked
//
// Each loss has its named reaction:
// - autopilot link (no heartbeat) or PX4 leaving OFFBOARD in flight (RC
//   takeover, its own failsafe): `autopilot-failsafe`; PX4 flies its own
//   failsafe, we stop commanding (never fight a pilot's takeover);
// - vision beyond the agent's hold time, or a peer's failsafe: the agent's
//   failsafe descent (control::DroneAgent), then landing;
// - peers silent for peer_land_after_s: landing;
// - operator silent for operator_land_after_s: the agent holds first
//   (operator_timeout_s), then landing;
// - the operator's kill: motors off.
// It never arms by itself: only on the operator's arm, only when every drone
// reports ready, never in a dry run, and never beside a robot in flight (a
// restarted drone) unless the operator allowed the rejoin.
//
// Pure logic: the flight program gives it what the links say at each control
// step and does what it asks. Every transition is reported with its reason.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "fpr/common/time.h"
#include "fpr/control/messages.h"

namespace fpr::onboard {

enum class FlightState : std::uint8_t {
  kConnecting = 0,
  kConnected = 1,
  kReady = 2,
  kArming = 3,
  kStarting = 4,
  kFlying = 5,
  kLanding = 6,
  kDisarmed = 7,
  kAutopilotFailsafe = 8,
};
const char* ToString(FlightState s);
// Whether a drone in state s counts as ready for the robot's arming.
bool CountsAsReady(FlightState s);
// Whether a drone in state s has begun the robot's start (arming or later).
bool IsStarting(FlightState s);
// Whether a drone in state s is in the air (or might be).
bool IsAirborne(FlightState s);

struct SupervisorConfig {
  double frame_timeout_s = 0.5;  // no frame for this long: the camera has stalled
  // Ready is left only after this long without its conditions (a marker
  // missed for a few frames on the ground is no reason).
  double ready_grace_s = 0.5;
  double arm_stream_s = 1.0;  // setpoints streamed before arming (PX4 wants > 2 Hz for about 1 s)
  // The operator's arm waits this long for every drone to be ready (their
  // statuses come at 5 Hz), and each drone arms its motors only once every
  // drone has begun the start: none flies alone.
  double arm_window_s = 1.0;
  double start_timeout_s = 5.0;        // arming and OFFBOARD within this, or disarm and back to ready
  double peer_land_after_s = 2.0;      // peers silent for this long in flight: land
  double operator_land_after_s = 5.0;  // the operator silent for this long in flight: land
  double disarm_timeout_s = 3.0;       // landed: disarm asked again until this, then reported
  bool dry_run = false;                // everything but arming (props off on the bench)
};

// What the links say at a control step.
struct SupervisorInputs {
  TimeNs t_ns = 0;
  bool autopilot_connected = false;  // its heartbeat fresh and its clock mapped (TIMESYNC)
  bool autopilot_heartbeat = false;  // its heartbeat fresh (so a missing link is named right)
  bool armed = false;
  bool offboard = false;
  bool autopilot_landed = false;  // PX4's land detector: on the ground (EXTENDED_SYS_STATE)
  bool has_frame = false;         // a frame ever
  TimeNs last_frame_ns = 0;
  bool marker_tracking = false;   // the filter tracks the relative pose
  bool filter_converged = false;  // and its covariance is small enough to fly on
  bool peers_fresh = false;       // every peer's zeta within the agent's peer timeout
  TimeNs peers_heard_ns = 0;      // the last instant every peer was fresh
  int drones_ready = 0;           // drones whose status counts as ready, this one included
  int drones_starting = 0;        // drones arming or later (IsStarting), this one included
  int drones = 0;                 // n
  bool peer_airborne = false;     // a peer reports itself airborne (we are a restart)
  bool has_operator = false;
  TimeNs last_operator_ns = 0;  // the last reference or action received
  bool agent_failsafe = false;  // the agent's failsafe descent
  bool agent_landed = false;    // its touchdown
};

// What the flight program does at this step.
struct SupervisorOutputs {
  bool stream = false;     // send a setpoint
  bool use_agent = false;  // the agent's command; else level at idle thrust
  bool request_arm = false;
  bool request_offboard = false;
  bool request_disarm = false;
  bool request_kill = false;
  bool agent_land = false;  // call DroneAgent::Land
};

class FlightSupervisor {
 public:
  using TransitionFn = std::function<void(TimeNs, FlightState from, FlightState to, const std::string& reason)>;
  FlightSupervisor(const SupervisorConfig& config, TransitionFn on_transition = {});

  // An operator action addressed to this drone (or to all), taken only in
  // the state it is meant for: an arm in ready (pending there for
  // arm_window_s), a land from arming to flying, a kill whenever the motors
  // may run. Any other is dropped at once, and the refusal reported (a
  // same-state transition, its reason()): never kept for a later state.
  void OnAction(TimeNs t_ns, control::OperatorAction action);
  // Ctrl-C: land when flying, disarm when landed, then done().
  void RequestShutdown(TimeNs t_ns);

  SupervisorOutputs Step(const SupervisorInputs& in);

  FlightState state() const { return state_; }
  // Why it is in its state, or what it waits for.
  const std::string& reason() const { return reason_; }
  // The program may exit: shut down and not armed.
  bool done() const { return done_; }
  // The last action refused or ignored, and when (-1: none): reason() moves
  // on at the next step, so the operator's table shows this for a while.
  const std::string& last_refusal() const { return last_refusal_; }
  TimeNs last_refusal_ns() const { return last_refusal_ns_; }

 private:
  void Go(TimeNs t, FlightState to, const std::string& reason);
  void Wait(const std::string& what) { reason_ = what; }
  void Refuse(TimeNs t, const std::string& why);
  std::string Missing(const SupervisorInputs& in) const;

  SupervisorConfig config_;
  TransitionFn on_transition_;
  FlightState state_ = FlightState::kConnecting;
  std::string reason_ = "starting";
  TimeNs since_ns_ = 0;  // entered the current state
  bool arm_requested_ = false, land_requested_ = false, kill_requested_ = false, rejoin_allowed_ = false;
  bool shutdown_ = false, done_ = false;
  TimeNs offboard_asked_ns_ = -1;
  TimeNs disarm_asked_ns_ = -1;
  TimeNs unready_since_ns_ = -1;  // in ready, its conditions missing since
  TimeNs arm_asked_ns_ = -1;      // the operator's arm, pending in ready
  bool motors_asked_ = false;     // the arm sent to the autopilot
  std::string last_refusal_;
  TimeNs last_refusal_ns_ = -1;
};

}  // namespace fpr::onboard
