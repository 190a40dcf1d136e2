// The simulator's plant and autopilot on their own: MuJoCo's generated world
// against our model's geometry and masses, the rotors' actuation against the
// allocation, and the PX4-like autopilot's attitude and mixer logic.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../support/random_robot.h"
#include "fpr/model/robot_model.h"
#include "fpr/sim/flight_world.h"
#include "fpr/sim/px4_vehicle.h"

namespace fpr::sim {
namespace {

model::RobotDescription Prototype() {
  return model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
}

TEST(FlightWorld, StateAndQuadrotorsMatchTheModelsGeometry) {
  const model::RobotDescription robot = Prototype();
  const model::RobotModel model(robot);
  model::ModelWorkspace ws(model);
  FlightWorld world(robot, FlightWorldOptions{});
  // MuJoCo's total mass is the robot file's.
  double mass = 0;
  for (int b = 0; b < world.model()->nbody; ++b) mass += world.model()->body_mass[b];
  EXPECT_NEAR(mass, robot.TotalMass(), 1e-6);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
    std::vector<double> yaw = {0.3 * trial, -0.2 * trial, 1.0};
    world.Reset(q, yaw, 2.0);
    Eigen::VectorXd q_back(model.nq()), nu(model.nv());
    world.ReadState(q_back, nu);
    EXPECT_LT((q_back - q).norm(), 1e-12);
    EXPECT_LT(nu.norm(), 1e-15);
    model.ComputeIgm(q, ws);
    for (int i = 0; i < 3; ++i) {
      const QuadrotorState s = world.Quadrotor(i);
      EXPECT_LT((s.X_WB.translation() - ws.p_WB.segment<3>(3 * i)).norm(), 1e-9) << trial;
      const Eigen::Vector3d rpy = RollPitchYawFromRotation(s.X_WB.linear());
      EXPECT_NEAR(rpy.x(), 0, 1e-9);
      EXPECT_NEAR(rpy.y(), 0, 1e-9);
      EXPECT_NEAR(std::remainder(rpy.z() - yaw[static_cast<std::size_t>(i)], 2 * M_PI), 0, 1e-9);
      EXPECT_LT((world.RotorThrusts(i) - Eigen::Vector4d::Constant(2.0)).norm(), 1e-12);
    }
  }
}

TEST(FlightWorld, RotorsPushAlongTheBodyAxisWithTheirDragTorque) {
  // One quadrotor's rotors against the allocation: MuJoCo's actuator forces
  // mapped to the quadrotor's ball joint are the torques A f predicts.
  const model::RobotDescription robot = Prototype();
  FlightWorldOptions o;
  FlightWorld world(robot, o);
  const model::RobotModel model(robot);
  world.Reset(model.NominalConfiguration(), {0.4, 0.0, 0.0}, 0.0);
  const Px4LikeVehicle v(o.vehicle, robot.thrust_min, robot.thrust_max, robot.thrust_model_factor);
  const Eigen::Vector4d f(1.0, 2.0, 3.5, 0.5);
  // Set the motors' state directly (no lag) and evaluate.
  mjData* d = world.data();
  const int a0 = mj_name2id(world.model(), mjOBJ_ACTUATOR, "rotor0_0");
  for (int k = 0; k < 4; ++k) d->act[a0 + k] = f(k);
  mj_forward(world.model(), d);
  // The ball joint's three dofs take the torque about B's centre, in B.
  const int ball = mj_name2id(world.model(), mjOBJ_JOINT, "ball0");
  const int dof = world.model()->jnt_dofadr[ball];
  const Eigen::Vector3d torque_mj(d->qfrc_actuator[dof], d->qfrc_actuator[dof + 1], d->qfrc_actuator[dof + 2]);
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
  double thrust = 0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d r = v.RotorPosition(k);
    torque += r.cross(Eigen::Vector3d(0, 0, f(k)));
    torque.z() += -Px4LikeVehicle::RotorSpin(k) * o.vehicle.drag_coefficient * f(k);
    thrust += f(k);
  }
  EXPECT_LT((torque_mj - torque).norm(), 1e-9) << torque_mj.transpose() << " vs " << torque.transpose();
  // The total thrust reaches the robot: the actuator force on the platform's
  // vertical dof is the thrust's vertical component (the quadrotor is level).
  EXPECT_NEAR(d->qfrc_actuator[2], thrust, 1e-9);
}

TEST(Px4LikeVehicle, AtTheSetpointNoRateIsAskedAndYawIsWeighted) {
  const VehicleParams p;
  Px4LikeVehicle v(p, 0.5, 26.0, 0.3);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 0.1, 1).normalized()));
  control::AutopilotCommand c{q, 0.5};
  v.Step(0.004, c, q, Eigen::Vector3d::Zero());
  EXPECT_LT(v.rate_setpoint().norm(), 1e-12);
  // A small yaw error alone: rate about z of MC_YAW_P times the error.
  c.q_OB = q * Eigen::Quaterniond(Eigen::AngleAxisd(2 * kDeg, Eigen::Vector3d::UnitZ()));
  v.Step(0.004, c, q, Eigen::Vector3d::Zero());
  EXPECT_NEAR(v.rate_setpoint().z(), p.attitude_gain_yaw * 2 * kDeg, 1e-3 * p.attitude_gain_yaw * 2 * kDeg);
  EXPECT_LT(v.rate_setpoint().head<2>().norm(), 1e-9);
  // A small tilt error alone: roll/pitch rates of MC_ROLL_P times it.
  c.q_OB = q * Eigen::Quaterniond(Eigen::AngleAxisd(2 * kDeg, Eigen::Vector3d::UnitX()));
  v.Step(0.004, c, q, Eigen::Vector3d::Zero());
  EXPECT_NEAR(v.rate_setpoint().x(), p.attitude_gain_roll_pitch * 2 * kDeg, 1e-3);
  // Tilt first: with a large yaw error and a tilt error, the tilt is still
  // corrected at its full gain while the yaw is only partly.
  c.q_OB = q * Eigen::Quaterniond(Eigen::AngleAxisd(2 * kDeg, Eigen::Vector3d::UnitX())) *
           Eigen::Quaterniond(Eigen::AngleAxisd(120 * kDeg, Eigen::Vector3d::UnitZ()));
  v.Step(0.004, c, q, Eigen::Vector3d::Zero());
  EXPECT_GT(std::abs(v.rate_setpoint().head<2>().norm()), 0.9 * p.attitude_gain_roll_pitch * 2 * kDeg);
  EXPECT_LE(std::abs(v.rate_setpoint().z()), p.max_rate_yaw + 1e-12);
}

TEST(Px4LikeVehicle, TheMixerKeepsTheTorquesWhenThrustSaturatesAndCountsIt) {
  const VehicleParams p;
  Px4LikeVehicle v(p, 0.5, 26.0, 0.3);
  const Eigen::Quaterniond level = Eigen::Quaterniond::Identity();
  // Unsaturated: the rotors sum to the commanded thrust.
  control::AutopilotCommand c{level, 0.5};
  Eigen::Vector4d f = v.Step(0.004, c, level, Eigen::Vector3d::Zero());
  EXPECT_NEAR(f.sum(), v.thrust_curve().Newtons(0.5), 1e-9);
  EXPECT_EQ(v.saturation_count(), 0);
  // Full thrust and a roll rate error: the collective gives way, the roll
  // torque is delivered as asked, and the step is counted.
  c.thrust = 1.0;
  f = v.Step(0.004, c, level, Eigen::Vector3d(-0.5, 0, 0));
  EXPECT_LE(f.maxCoeff(), 26.0 / 4 + 1e-12);
  EXPECT_LT(f.sum(), 26.0);
  double tau_x = 0;
  for (int k = 0; k < 4; ++k) tau_x += v.RotorPosition(k).y() * f(k);
  // I (K_p e - K_d dw/dt): the rate error 0.5 rad/s, the gyro's change since
  // the last step -0.5 rad/s in 4 ms, the integral not yet started.
  EXPECT_NEAR(tau_x, p.inertia.x() * (p.rate_p.x() * 0.5 + p.rate_d.x() * 0.5 / 0.004), 1e-9);
  EXPECT_EQ(v.saturation_count(), 1);
}

}  // namespace
}  // namespace fpr::sim
