// The control step (kinematics, dynamics, observer, law, eq. 29 per
// quadrotor) must not touch the heap once constructed: it runs at 50 Hz on
// board. Compiled with the model and control sources under
// EIGEN_RUNTIME_NO_MALLOC, so that an Eigen allocation inside aborts.
#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "this test must be compiled with EIGEN_RUNTIME_NO_MALLOC"
#endif

#include <gtest/gtest.h>

#include <random>

#include "../support/random_robot.h"
#include "fpr/control/centralized_controller.h"
#include "fpr/control/drone_agent.h"
#include "fpr/control/impedance_controller.h"
#include "fpr/control/teleop_reference.h"
#include "fpr/control/thrust_command.h"
#include "fpr/control/wrench_observer.h"

namespace fpr::control {
namespace {

TEST(ControlNoAllocationDeathTest, TheGuardIsLive) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(32);
        v.setZero();
      },
      "");
}

TEST(ControlNoAllocation, AControlStepForThreeToSixLegs) {
  std::mt19937 rng(5);
  for (int legs = 3; legs <= 6; ++legs) {
    const model::RobotModel model(test::RandomRobot(legs, rng));
    model::ModelWorkspace ws(model);
    WrenchObserver observer(model, ObserverGains{});
    ImpedanceController law(model, ImpedanceGains{});
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng), q_d = model.NominalConfiguration();
    const Eigen::VectorXd nu = test::RandomVelocity(model, rng), zero = Eigen::VectorXd::Zero(model.nv());
    Eigen::VectorXd tau = zero;
    int ok = 0;
    Eigen::internal::set_is_malloc_allowed(false);
    for (int k = 0; k < 3; ++k) {
      model.ComputeKinematics(q, ws);
      model.ComputeDynamics(q, nu, ws);
      const Eigen::VectorXd& est = observer.Update(20'000'000 * k, nu, ws, tau);
      ok += law.Compute(q, nu, ws, q_d, zero, zero, est, zero) == ControlStatus::kOk;
      model::RobotModel::ActuationWrench(ws.J, law.thrust_forces(), tau);
      for (int i = 0; i < legs; ++i) {
        const AttitudeThrust a = AttitudeThrustFromForce(law.thrust_forces().segment<3>(3 * i), 0.3, ThrustLimits{});
        EXPECT_TRUE(a.q_FB.coeffs().allFinite());
        EXPECT_TRUE(AttitudeInOnboardFrame(a.q_FB, 0.1, 0.2).coeffs().allFinite());
      }
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(ok, 3) << legs;
  }
}

TEST(ControlNoAllocation, TheCentralizedControllerAndTheReferenceFilter) {
  std::mt19937 rng(6);
  for (int legs = 3; legs <= 5; ++legs) {
    const model::RobotModel model(test::RandomRobot(legs, rng));
    CentralizedControllerConfig config;
    CentralizedController controller(model, config);
    TeleopReference teleop(model);
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng), nu = test::RandomVelocity(model, rng);
    teleop.Reset(q);
    ControlReference ref;
    ref.q_d = q;
    ref.nu_d = ref.nudot_d = ref.tau_e_d = Eigen::VectorXd::Zero(model.nv());
    std::vector<QuadrotorMeasurement> quads(static_cast<std::size_t>(legs));
    TeleopInput in;
    in.legs = q.tail(legs);
    in.v_H = Eigen::Vector3d(0.1, 0, 0);
    int ok = 0;
    Eigen::internal::set_is_malloc_allowed(false);
    for (int k = 0; k < 3; ++k) {
      teleop.Step(0.02, in);
      teleop.Fill(ref);
      ok += controller.Step(20'000'000 * k, q, nu, quads, ref) == ControlStatus::kOk;
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(ok, 3) << legs;
    EXPECT_TRUE(controller.commands()[0].q_OB.coeffs().allFinite());
  }
}

// The same step with the velocity from the robot's geometry (issue 30).
TEST(ControlNoAllocation, ADroneAgentsStepWithTheVelocityFromGeometry) {
  std::mt19937 rng(8);
  const model::RobotModel model(test::RandomRobot(3, rng));
  DroneAgentConfig config;
  config.velocity_from_geometry = true;
  DroneAgent agent(model, 1, config);
  ControlReference ref, flat;
  ref.q_d = model.NominalConfiguration();
  ref.nu_d = ref.nudot_d = ref.tau_e_d = Eigen::VectorXd::Zero(model.nv());
  flat = ref;
  FlatReferenceFromWorld(ref, flat);
  DroneMeasurement m;
  m.X_PB.translation() = Eigen::Vector3d(0.5, 0.2, -0.6);
  m.v_PB_P = Eigen::Vector3d(0.01, -0.02, 0.03);
  InformationVector peer;
  peer.drone = 0;
  peer.thetadot = 0.1;
  int ok = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 1; k <= 3; ++k) {
    peer.t_ns = 20'000'000 * k;
    agent.Receive(peer);
    ok += agent.Step(20'000'000 * k, m, flat) == ControlStatus::kOk;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(ok, 3);
}

TEST(ControlNoAllocation, ADroneAgentsStep) {
  std::mt19937 rng(7);
  const model::RobotModel model(test::RandomRobot(3, rng));
  DroneAgentConfig config;
  DroneAgent agent(model, 1, config);
  ControlReference ref, flat;
  ref.q_d = model.NominalConfiguration();
  ref.nu_d = ref.nudot_d = ref.tau_e_d = Eigen::VectorXd::Zero(model.nv());
  flat = ref;
  DroneMeasurement m;
  m.X_PB.translation() = Eigen::Vector3d(0.5, 0.2, -0.6);
  InformationVector peer;
  peer.drone = 0;
  int ok = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 1; k <= 3; ++k) {
    peer.t_ns = 20'000'000 * k;
    agent.Receive(peer);
    FlatReferenceFromWorld(ref, flat);
    ok += agent.Step(20'000'000 * k, m, flat) == ControlStatus::kOk;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(ok, 3);
  EXPECT_TRUE(agent.peer_fresh(0));
  EXPECT_FALSE(agent.peer_fresh(2));  // never heard of: on desired values
  EXPECT_EQ(agent.stale_peer_steps(), 3);

  // The marker lost (the hold, then the failsafe) on the operator's commands.
  OperatorCommand command;
  command.reference = flat;
  m.relative_pose_tracking = false;
  ok = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 4; k <= 60; ++k) {
    command.t_ns = 20'000'000 * k;
    agent.ReceiveOperator(command);
    ok += agent.Step(20'000'000 * k, m) == ControlStatus::kOk;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(ok, 57);
  EXPECT_EQ(agent.holding_steps(), 57);
  EXPECT_TRUE(agent.mode().failsafe);
}

}  // namespace
}  // namespace fpr::control
