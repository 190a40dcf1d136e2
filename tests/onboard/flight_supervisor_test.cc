// The flight state machine: it reaches ready only on what it needs and says
// what it waits for, it never arms by itself, each loss gets its reaction,
// the kill stops the motors in any state, and a shutdown lands first.
#include "fpr/onboard/flight_supervisor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace fpr::onboard {
namespace {

using control::OperatorAction;
constexpr TimeNs kStep = 20'000'000;  // 50 Hz

// Everything a drone on the ground needs to be ready, at t.
SupervisorInputs Good(TimeNs t) {
  SupervisorInputs in;
  in.t_ns = t;
  in.autopilot_connected = true;
  in.has_frame = true;
  in.last_frame_ns = t;
  in.marker_tracking = true;
  in.filter_converged = true;
  in.peers_fresh = true;
  in.peers_heard_ns = t;
  in.drones = 3;
  in.drones_ready = 3;
  in.drones_starting = 3;
  in.has_operator = true;
  in.last_operator_ns = t;
  return in;
}

struct Flight {
  std::vector<std::string> log;
  FlightSupervisor s;
  TimeNs t = 0;
  explicit Flight(SupervisorConfig c = {})
      : s(c, [this](TimeNs, FlightState from, FlightState to, const std::string& why) {
          log.push_back(std::string(ToString(from)) + "->" + ToString(to) + ": " + why);
        }) {}
  // Steps with the inputs `f` makes from the good ones until the state is
  // `until` (or `max_steps`); collects the outputs.
  // `react` plays the autopilot: it sees each step's outputs at once.
  std::vector<SupervisorOutputs> Until(FlightState until, const std::function<void(SupervisorInputs&)>& f = {},
                                       const std::function<void(const SupervisorOutputs&)>& react = {},
                                       int max_steps = 1000) {
    std::vector<SupervisorOutputs> outs;
    for (int k = 0; k < max_steps && s.state() != until; ++k, t += kStep) {
      SupervisorInputs in = Good(t);
      if (f) f(in);
      outs.push_back(s.Step(in));
      if (react) react(outs.back());
    }
    EXPECT_EQ(s.state(), until) << s.reason();
    return outs;
  }
};

TEST(FlightSupervisor, ReadyOnlyOnWhatItNeedsAndSaysWhatItWaitsFor) {
  Flight r;
  SupervisorInputs in = Good(0);
  in.autopilot_connected = false;
  in.has_frame = false;
  r.s.Step(in);
  EXPECT_EQ(r.s.state(), FlightState::kConnecting);
  EXPECT_EQ(r.s.reason(), "waiting for the autopilot's heartbeat, camera frames (none yet)");
  in = Good(kStep);
  in.last_frame_ns = 0;
  in.t_ns = NsFromSeconds(0.8);
  r.s.Step(in);
  EXPECT_NE(r.s.reason().find("stalled: none for 0.8 s"), std::string::npos) << r.s.reason();
  in = Good(NsFromSeconds(1.0));
  in.filter_converged = false;
  r.s.Step(in);
  EXPECT_EQ(r.s.state(), FlightState::kConnected);
  r.s.Step(in);
  EXPECT_EQ(r.s.reason(), "waiting for the filter to converge");
  in.filter_converged = true;
  r.s.Step(in);
  EXPECT_EQ(r.s.state(), FlightState::kReady);
  // The marker missed for a few frames: still ready (the grace, 0.5 s).
  in.t_ns += kStep;
  in.last_frame_ns = in.t_ns;
  in.marker_tracking = false;
  r.s.Step(in);
  EXPECT_EQ(r.s.state(), FlightState::kReady);
  EXPECT_EQ(r.s.reason(), "waiting for the marker");
  in.marker_tracking = true;
  in.t_ns += kStep;
  in.last_frame_ns = in.t_ns;
  r.s.Step(in);
  // A stalled camera takes it back once the grace has passed.
  const TimeNs stalled = in.t_ns;
  for (in.t_ns = stalled; in.t_ns < stalled + NsFromSeconds(1.2) && r.s.state() == FlightState::kReady;
       in.t_ns += kStep) {
    r.s.Step(in);
  }
  EXPECT_EQ(r.s.state(), FlightState::kConnecting);
  EXPECT_GE(SecondsFromNs(in.t_ns - stalled), 0.5 + 0.5) << "the frame timeout, then the grace";
}

TEST(FlightSupervisor, NeverArmsByItself) {
  Flight r;
  const auto outs = r.Until(FlightState::kReady);
  for (int k = 0; k < 500; ++k, r.t += kStep) {
    const SupervisorOutputs o = r.s.Step(Good(r.t));
    EXPECT_FALSE(o.request_arm || o.stream);
  }
  EXPECT_EQ(r.s.state(), FlightState::kReady);
}

TEST(FlightSupervisor, ArmIsRefusedUnlessAllAreReadyInADryRunAndBesideARobotInFlight) {
  Flight r;
  r.Until(FlightState::kReady);
  r.s.OnAction(r.t, OperatorAction::kArm);
  SupervisorInputs in = Good(r.t);
  in.drones_ready = 2;
  r.s.Step(in);
  EXPECT_EQ(r.s.reason(), "arm pending: 2 of 3 drones ready") << "the others' statuses may be late";
  in = Good(r.t + NsFromSeconds(1.0));
  in.drones_ready = 2;
  r.s.Step(in);
  EXPECT_EQ(r.s.state(), FlightState::kReady);
  EXPECT_EQ(r.s.reason(), "arm refused: 2 of 3 drones ready");
  // A restart beside a flying robot: refused until the operator allows it.
  r.s.OnAction(r.t, OperatorAction::kArm);
  in.drones_ready = 3;
  in.peer_airborne = true;
  r.s.Step(in);
  EXPECT_NE(r.s.reason().find("rejoins only when the operator allows it"), std::string::npos);
  r.s.OnAction(r.t, OperatorAction::kAllowRejoin);
  r.s.OnAction(r.t, OperatorAction::kArm);
  r.s.Step(in);
  EXPECT_EQ(r.s.state(), FlightState::kArming);

  SupervisorConfig dry;
  dry.dry_run = true;
  Flight d(dry);
  d.Until(FlightState::kReady);
  d.s.OnAction(d.t, OperatorAction::kArm);
  d.s.Step(Good(d.t));
  EXPECT_EQ(d.s.state(), FlightState::kReady);
  EXPECT_EQ(d.s.reason(), "dry run: the operator's arm is not obeyed");
}

// An action counts only in the state it was meant for: an arm given while
// the drone is not ready, or pending when ready is lost, is dropped and the
// refusal logged; a land given on the ground is not obeyed after take-off.
TEST(FlightSupervisor, AnActionOutOfItsStateIsDroppedAndTheOperatorTold) {
  Flight r;
  SupervisorInputs in = Good(r.t);
  in.autopilot_connected = false;
  r.s.Step(in);
  ASSERT_EQ(r.s.state(), FlightState::kConnecting);
  r.s.OnAction(r.t, OperatorAction::kArm);
  ASSERT_FALSE(r.log.empty());
  EXPECT_NE(r.log.back().find("connecting->connecting: arm refused: this drone is connecting"), std::string::npos)
      << r.log.back();
  EXPECT_NE(r.s.reason().find("arm refused"), std::string::npos);
  r.s.OnAction(r.t, OperatorAction::kLand);
  EXPECT_NE(r.log.back().find("land ignored: this drone is connecting"), std::string::npos) << r.log.back();
  // The autopilots come up seconds later: nothing arms.
  r.Until(FlightState::kReady);
  for (int k = 0; k < 500; ++k, r.t += kStep) EXPECT_FALSE(r.s.Step(Good(r.t)).request_arm);
  EXPECT_EQ(r.s.state(), FlightState::kReady);

  // Pending in ready (a peer late), then this drone's ready lost: dropped.
  r.s.OnAction(r.t, OperatorAction::kArm);
  in = Good(r.t);
  in.drones_ready = 2;
  r.s.Step(in);
  ASSERT_NE(r.s.reason().find("arm pending"), std::string::npos);
  r.t += kStep;
  in = Good(r.t);
  in.marker_tracking = false;
  r.s.Step(in);
  EXPECT_NE(r.log.back().find("arm refused: this drone is not ready now"), std::string::npos) << r.log.back();
  for (int k = 0; k < 200; ++k, r.t += kStep) r.s.Step(Good(r.t));
  EXPECT_EQ(r.s.state(), FlightState::kReady) << "not armed when ready came back";

  // A land on the ground is not kept for the flight.
  r.s.OnAction(r.t, OperatorAction::kLand);
  r.s.OnAction(r.t, OperatorAction::kArm);
  bool armed = false, offboard = false;
  r.Until(
      FlightState::kFlying,
      [&](SupervisorInputs& i) {
        i.armed = armed;
        i.offboard = offboard;
      },
      [&](const SupervisorOutputs& o) {
        armed = armed || o.request_arm;
        offboard = offboard || o.request_offboard;
      });
  for (int k = 0; k < 50; ++k, r.t += kStep) {
    SupervisorInputs i = Good(r.t);
    i.armed = i.offboard = true;
    EXPECT_FALSE(r.s.Step(i).agent_land);
  }
  EXPECT_EQ(r.s.state(), FlightState::kFlying);
  // A kill with the motors off is answered, not kept.
  Flight g;
  g.s.OnAction(g.t, OperatorAction::kKill);
  g.s.Step(Good(g.t));
  EXPECT_NE(std::find_if(g.log.begin(), g.log.end(),
                         [](const std::string& l) { return l.find("kill: the motors are not running") != l.npos; }),
            g.log.end());
}

// PX4's order without a local position: the operator's arm -> idle
// setpoints streamed for arm_stream_s -> OFFBOARD (disarmed) -> arm in it ->
// fly on the agent -> land -> touchdown -> PX4's land detector -> disarm.
TEST(FlightSupervisor, TheWholeFlight) {
  Flight r;
  r.Until(FlightState::kReady);
  r.s.OnAction(r.t, OperatorAction::kArm);
  bool armed = false, offboard = false, landed = false, px4_landed = true;
  int streamed_before_offboard = 0, arm_requests = 0, offboard_requests = 0, disarm_requests = 0;
  auto px4 = [&](SupervisorInputs& in) {
    in.armed = armed;
    in.offboard = offboard;
    in.agent_landed = landed;
    in.autopilot_landed = px4_landed;
  };
  r.Until(FlightState::kStarting, px4, [&](const SupervisorOutputs& o) {
    if (o.stream && offboard_requests == 0) ++streamed_before_offboard;
    EXPECT_FALSE(o.use_agent) << "idle setpoints before the take-off";
    EXPECT_FALSE(o.request_arm) << "no arm before OFFBOARD";
    if (o.request_offboard) {
      ++offboard_requests;
      offboard = offboard_requests == 2;  // PX4 refuses the first
    }
  });
  EXPECT_EQ(offboard_requests, 2);
  EXPECT_GE(streamed_before_offboard, 50) << "a second of setpoints at 50 Hz before OFFBOARD";
  r.Until(FlightState::kFlying, px4, [&](const SupervisorOutputs& o) {
    if (o.request_arm) {
      ++arm_requests;
      armed = true;  // PX4 accepts, in OFFBOARD
      px4_landed = false;
    }
  });
  EXPECT_EQ(arm_requests, 1);
  r.s.OnAction(r.t, OperatorAction::kLand);
  const auto to_landing = r.Until(FlightState::kLanding, px4);
  EXPECT_TRUE(to_landing.back().agent_land && to_landing.back().use_agent);
  for (int k = 0; k < 10; ++k, r.t += kStep) {
    SupervisorInputs in = Good(r.t);
    px4(in);
    EXPECT_TRUE(r.s.Step(in).use_agent);
  }
  // Touched down: no disarm until PX4's land detector says landed.
  landed = true;
  for (int k = 0; k < 100; ++k, r.t += kStep) {
    SupervisorInputs in = Good(r.t);
    px4(in);
    const SupervisorOutputs o = r.s.Step(in);
    EXPECT_FALSE(o.request_disarm) << "PX4 has not seen it landed";
    EXPECT_TRUE(o.stream && o.use_agent) << "the agent's idle thrust goes on";
  }
  EXPECT_EQ(r.s.reason(), "touched down: waiting for PX4's land detector (EXTENDED_SYS_STATE)");
  px4_landed = true;
  r.Until(FlightState::kDisarmed, px4, [&](const SupervisorOutputs& o) {
    if (o.request_disarm) {
      ++disarm_requests;
      armed = false;
    }
  });
  EXPECT_EQ(disarm_requests, 1);
  EXPECT_EQ(r.s.reason(), "touched down and disarmed");
  const std::vector<std::string> expected = {
      "connecting->connected: autopilot heard, frames coming, marker tracked",
      "connected->ready: filter converged, every peer fresh",
      "ready->arming: the operator armed",
      "arming->starting: OFFBOARD engaged",
      "starting->flying: armed in OFFBOARD",
      "flying->landing: the operator's land",
      "landing->disarmed: touched down and disarmed",
  };
  EXPECT_EQ(r.log, expected);
}

// From the air, with `loss` applied to the inputs: the state and reason reached.
std::pair<FlightState, std::string> AfterLoss(const std::function<void(SupervisorInputs&, TimeNs since)>& loss,
                                              SupervisorOutputs* last = nullptr) {
  Flight r;
  r.Until(FlightState::kReady);
  r.s.OnAction(r.t, OperatorAction::kArm);
  auto flying = [](SupervisorInputs& in) { in.armed = in.offboard = true; };
  r.Until(FlightState::kFlying, flying);
  const TimeNs since = r.t;
  const FlightState before = r.s.state();
  for (int k = 0; k < 500 && r.s.state() == before; ++k, r.t += kStep) {
    SupervisorInputs in = Good(r.t);
    flying(in);
    loss(in, since);
    const SupervisorOutputs o = r.s.Step(in);
    if (last) *last = o;
  }
  return {r.s.state(), r.s.reason()};
}

TEST(FlightSupervisor, EachLossHasItsReaction) {
  SupervisorOutputs o;
  auto [s1, why1] = AfterLoss([](SupervisorInputs& in, TimeNs) { in.autopilot_connected = false; }, &o);
  EXPECT_EQ(s1, FlightState::kAutopilotFailsafe);
  EXPECT_EQ(why1, "autopilot link lost in flight: PX4's own failsafe flies");
  auto [s2, why2] = AfterLoss([](SupervisorInputs& in, TimeNs) { in.offboard = false; });
  EXPECT_EQ(s2, FlightState::kAutopilotFailsafe);
  EXPECT_NE(why2.find("RC takeover"), std::string::npos);
  auto [s3, why3] = AfterLoss([](SupervisorInputs& in, TimeNs since) { in.peers_heard_ns = since; }, &o);
  EXPECT_EQ(s3, FlightState::kLanding);
  EXPECT_EQ(why3, "peers silent for 2.0 s: landing");
  EXPECT_TRUE(o.agent_land);
  auto [s4, why4] = AfterLoss([](SupervisorInputs& in, TimeNs since) { in.last_operator_ns = since; }, &o);
  EXPECT_EQ(s4, FlightState::kLanding);
  EXPECT_EQ(why4, "the operator silent for 5.0 s: landing");
  auto [s5, why5] = AfterLoss([](SupervisorInputs& in, TimeNs) { in.agent_failsafe = true; });
  EXPECT_EQ(s5, FlightState::kLanding);
  EXPECT_NE(why5.find("the agent's failsafe"), std::string::npos);
  auto [s6, why6] = AfterLoss([](SupervisorInputs& in, TimeNs) { in.armed = false; });
  EXPECT_EQ(s6, FlightState::kDisarmed);
}

// None flies alone: a drone that began the start asks OFFBOARD and arms
// only once every drone has, and drops the start (disarming) when one
// leaves it.
TEST(FlightSupervisor, NoDroneArmsAlone) {
  Flight r;
  r.Until(FlightState::kReady);
  r.s.OnAction(r.t, OperatorAction::kArm);
  int starting = 1;
  bool armed = false, offboard = false;
  int arms = 0, offboards = 0;
  auto px4 = [&](SupervisorInputs& in) {
    in.drones_starting = starting;
    in.armed = armed;
    in.offboard = offboard;
  };
  auto react = [&](const SupervisorOutputs& o) {
    arms += o.request_arm ? 1 : 0;
    offboards += o.request_offboard ? 1 : 0;
    armed = armed || o.request_arm;
    offboard = offboard || o.request_offboard;
  };
  r.Until(FlightState::kArming, px4, react);
  for (int k = 0; k < 100; ++k, r.t += kStep) {  // 2 s with the others not starting
    SupervisorInputs in = Good(r.t);
    px4(in);
    react(r.s.Step(in));
  }
  EXPECT_EQ(arms + offboards, 0);
  EXPECT_EQ(r.s.reason(), "armed by the operator: waiting for every drone to begin (1 of 3)");
  starting = 3;
  r.Until(FlightState::kStarting, px4, react);
  EXPECT_EQ(offboards, 1);
  SupervisorInputs in = Good(r.t);
  px4(in);
  react(r.s.Step(in));
  EXPECT_EQ(arms, 1);
  starting = 2;  // one drone drops out before the take-off
  r.t += kStep;
  in = Good(r.t);
  px4(in);
  in.armed = false;  // its arm not yet answered
  EXPECT_FALSE(r.s.Step(in).request_arm);
  EXPECT_EQ(r.s.state(), FlightState::kReady);
  EXPECT_EQ(r.s.reason(), "a drone left the start: not armed");
}

TEST(FlightSupervisor, TheKillStopsTheMotorsInAnyArmedState) {
  for (const FlightState at : {FlightState::kArming, FlightState::kStarting, FlightState::kFlying}) {
    Flight r;
    r.Until(FlightState::kReady);
    r.s.OnAction(r.t, OperatorAction::kArm);
    auto px4 = [&](SupervisorInputs& in) {
      in.armed = at == FlightState::kFlying;  // armed in OFFBOARD; arming and starting are disarmed (or arming)
      in.offboard = at != FlightState::kArming;
    };
    r.Until(at, px4);
    r.s.OnAction(r.t, OperatorAction::kKill);
    SupervisorInputs in = Good(r.t);
    px4(in);
    in.armed = true;  // the motors may run: its arm may be on its way
    EXPECT_TRUE(r.s.Step(in).request_kill) << ToString(at);
    EXPECT_EQ(r.s.state(), FlightState::kDisarmed);
    EXPECT_EQ(r.s.reason(), "killed by the operator");
  }
}

TEST(FlightSupervisor, AShutdownLandsFirstThenIsDone) {
  Flight r;
  r.Until(FlightState::kReady);
  r.s.OnAction(r.t, OperatorAction::kArm);
  bool armed = false, offboard = false, landed = false;
  auto px4 = [&](SupervisorInputs& in) {
    in.armed = armed;
    in.offboard = offboard;
    in.agent_landed = landed;
    in.autopilot_landed = landed;
  };
  r.Until(FlightState::kFlying, px4, [&](const SupervisorOutputs& o) {
    armed = armed || o.request_arm;
    offboard = offboard || o.request_offboard;
  });
  r.s.RequestShutdown(r.t);
  const auto outs = r.Until(FlightState::kLanding, px4);
  EXPECT_TRUE(outs.back().agent_land);
  EXPECT_EQ(r.s.reason(), "shutdown asked: landing first");
  EXPECT_FALSE(r.s.done());
  landed = true;
  r.Until(FlightState::kDisarmed, px4, [&](const SupervisorOutputs& o) { armed = armed && !o.request_disarm; });
  SupervisorInputs in = Good(r.t);
  r.s.Step(in);
  EXPECT_TRUE(r.s.done());

  Flight idle;
  idle.Until(FlightState::kReady);
  idle.s.RequestShutdown(idle.t);
  idle.s.Step(Good(idle.t));
  EXPECT_TRUE(idle.s.done()) << "on the ground: nothing to land";
}

}  // namespace
}  // namespace fpr::onboard
