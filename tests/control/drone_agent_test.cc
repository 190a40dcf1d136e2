// The agent's own modes (issue 6): camera loss (hold, then the latched
// failsafe), the failsafe flag reaching the peers through zeta, the operator
// command timeout. The flights themselves are in fpr_sim_experiments_test.
#include "fpr/control/drone_agent.h"

#include <gtest/gtest.h>

#include "fpr/model/robot_description.h"
#include "fpr/model/robot_model.h"

namespace fpr::control {
namespace {

constexpr TimeNs kStep = 20'000'000;  // 50 Hz

struct Fixture {
  model::RobotModel model{model::LoadRobotDescription(std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml")};
  ControlReference flat;
  DroneMeasurement m;
  Fixture() {
    ControlReference world;
    world.q_d = model.NominalConfiguration();
    world.nu_d = world.nudot_d = world.tau_e_d = Eigen::VectorXd::Zero(model.nv());
    flat = world;
    FlatReferenceFromWorld(world, flat);
    // Drone 0 where the nominal configuration puts it, level.
    model::ModelWorkspace ws(model);
    model.ComputeIgm(model.NominalConfiguration(), ws);
    m.X_PB.translation() = ws.p_WB.segment<3>(0);
  }
  // Peers 1 and 2 fresh at t.
  void Peers(DroneAgent& a, TimeNs t, bool failsafe = false) {
    for (int j : {1, 2}) {
      InformationVector z;
      z.drone = j;
      z.t_ns = t;
      z.theta = model.description().nominal_leg_angles[static_cast<std::size_t>(j)];
      z.thrust_n = 5;
      z.failsafe = failsafe;
      a.Receive(z);
    }
  }
};

TEST(DroneAgent, CameraLossHoldsThenLatchesTheFailsafe) {
  Fixture f;
  DroneAgentConfig config;  // camera_hold_s = 1
  DroneAgent a(f.model, 0, config);
  TimeNs t = 0;
  for (int k = 0; k < 10; ++k, t += kStep) {
    f.Peers(a, t);
    ASSERT_EQ(a.Step(t, f.m, f.flat), ControlStatus::kOk);
  }
  EXPECT_FALSE(a.mode().holding);
  // The marker lost: held for camera_hold_s, the failsafe after.
  f.m.relative_pose_tracking = false;
  int held_without_failsafe = 0;
  for (int k = 0; k < 60; ++k, t += kStep) {
    f.Peers(a, t);
    a.Step(t, f.m, f.flat);
    EXPECT_TRUE(a.mode().holding);
    if (!a.mode().failsafe) ++held_without_failsafe;
  }
  EXPECT_EQ(held_without_failsafe, 51);  // 1 s at 50 Hz, and the step that reaches it
  EXPECT_TRUE(a.mode().failsafe);
  EXPECT_TRUE(a.zeta().failsafe);  // asked of the peers
  // The marker back: no longer holding, the failsafe stays (a landing).
  f.m.relative_pose_tracking = true;
  f.Peers(a, t);
  a.Step(t, f.m, f.flat);
  EXPECT_FALSE(a.mode().holding);
  EXPECT_TRUE(a.mode().failsafe);
  EXPECT_EQ(a.holding_steps(), 60);
}

TEST(DroneAgent, APeersFailsafeFlagIsFollowedOnlyWhenFresh) {
  Fixture f;
  DroneAgent a(f.model, 0, DroneAgentConfig{});
  f.Peers(a, 0, /*failsafe=*/true);
  // Stale by the time of the step (older than peer_timeout_s): ignored.
  a.Step(5 * kStep + kStep, f.m, f.flat);
  EXPECT_FALSE(a.mode().failsafe);
  EXPECT_EQ(a.mode().stale_peers, 2);
  f.Peers(a, 7 * kStep, true);
  a.Step(7 * kStep, f.m, f.flat);
  EXPECT_TRUE(a.mode().failsafe);
  EXPECT_FALSE(a.zeta().failsafe);  // not its own: it does not ask again
}

TEST(DroneAgent, AStaleOperatorCommandIsHeldWithZeroVelocity) {
  Fixture f;
  DroneAgentConfig config;  // operator_timeout_s = 0.5
  DroneAgent a(f.model, 0, config);
  a.Step(0, f.m);  // none yet: the nominal configuration, held
  EXPECT_TRUE(a.mode().operator_stale);
  OperatorCommand c;
  c.t_ns = kStep;
  c.reference = f.flat;
  c.reference.nu_d(0) = 0.3;  // 0.3 m/s along x_H
  a.ReceiveOperator(c);
  f.Peers(a, 2 * kStep);
  a.Step(2 * kStep, f.m);
  EXPECT_FALSE(a.mode().operator_stale);
  const Eigen::Vector3d f_moving = a.thrust_forces().segment<3>(0);
  // 0.6 s later with nothing new: held, the velocity command dropped.
  const TimeNs late = kStep + 600'000'000;
  f.Peers(a, late);
  a.Step(late, f.m);
  EXPECT_TRUE(a.mode().operator_stale);
  EXPECT_EQ(a.operator_stale_steps(), 2);
  EXPECT_GT((a.thrust_forces().segment<3>(0) - f_moving).norm(), 1e-3);  // the law no longer pushes along x
  // A late or malformed command is ignored.
  OperatorCommand old = c;
  old.t_ns = 0;
  a.ReceiveOperator(old);
  OperatorCommand wrong;
  wrong.t_ns = late + kStep;
  wrong.reference.q_d = Eigen::VectorXd::Zero(3);
  a.ReceiveOperator(wrong);
  a.Step(late + kStep, f.m);
  EXPECT_TRUE(a.mode().operator_stale);
}

}  // namespace
}  // namespace fpr::control
