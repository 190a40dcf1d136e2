// The operator's reference filter (eq. 27): its velocities and accelerations
// are the derivatives of its reference, and it keeps the robot file's
// leg-angle limits at run time, whatever the operator asks.
#include "fpr/control/teleop_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../support/random_robot.h"
#include "fpr/control/impedance_controller.h"
#include "fpr/model/robot_description.h"

namespace fpr::control {
namespace {

TEST(TeleopReference, LegAnglesAskedBeyondTheLimitsAreClampedAndCounted) {
  const model::RobotModel model(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")));
  const model::RobotDescription& robot = model.description();
  TeleopReference teleop(model, 1.0);
  teleop.Reset(model.NominalConfiguration());
  ControlReference r;
  r.q_d = model.NominalConfiguration();
  r.nu_d = r.nudot_d = r.tau_e_d = Eigen::VectorXd::Zero(model.nv());
  TeleopInput in;
  in.legs = Eigen::VectorXd::Constant(model.num_legs(), 80 * M_PI / 180);  // beyond 65 degrees
  in.legs(1) = 10 * M_PI / 180;                                            // below 35
  in.legs(2) = 50 * M_PI / 180;                                            // inside
  double highest = 0, lowest = 10;
  for (int k = 0; k < 500; ++k) {  // 10 s at 50 Hz: the filters settle
    teleop.Step(0.02, in);
    EXPECT_TRUE(teleop.legs_limited());
    teleop.Fill(r);
    highest = std::max(highest, r.q_d(7));
    lowest = std::min(lowest, r.q_d(8));
  }
  EXPECT_EQ(teleop.limited_steps(), 500);
  EXPECT_LE(highest, robot.leg_angle_max + 1e-12);
  EXPECT_GE(lowest, robot.leg_angle_min - 1e-12);
  EXPECT_NEAR(r.q_d(7), robot.leg_angle_max, 1e-6);
  EXPECT_NEAR(r.q_d(8), robot.leg_angle_min, 1e-6);
  EXPECT_NEAR(r.q_d(9), 50 * M_PI / 180, 1e-6);
  in.legs(0) = in.legs(1) = 50 * M_PI / 180;
  teleop.Step(0.02, in);
  EXPECT_FALSE(teleop.legs_limited());
  EXPECT_EQ(teleop.limited_steps(), 500);
}

TEST(TeleopReference, VelocitiesAndAccelerationsAreTheDerivativesOfTheReference) {
  const model::RobotModel model(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")));
  TeleopReference teleop(model, 1.0);
  teleop.Reset(model.NominalConfiguration());
  TeleopInput in;
  in.v_H = Eigen::Vector3d(0.2, -0.1, 0.05);
  in.yaw_rate = 0.3;
  in.roll = 0.1;
  in.pitch = -0.08;
  in.legs = Eigen::Vector3d(0.8, 0.9, 0.85);
  in.wrench_d << 0, 0, 5, 0, 0, 0;
  const int nv = model.nv();
  ControlReference a, b, c;
  for (ControlReference* r : {&a, &b, &c}) {
    r->q_d.resize(model.nq());
    r->nu_d.resize(nv);
    r->nudot_d.resize(nv);
    r->tau_e_d.resize(nv);
  }
  const double dt = 0.02;
  for (int k = 0; k < 40; ++k) teleop.Step(dt, in);  // mid-transient, 0.8 s in
  teleop.Fill(a);
  teleop.Step(dt, in);
  teleop.Fill(b);
  teleop.Step(dt, in);
  teleop.Fill(c);
  // nu_d at b against the central difference of q_d (eps_q on SO(3)), and
  // nudot_d against that of nu_d; to the filters' discretization.
  Eigen::VectorXd dq(nv);
  PoseError(c.q_d, a.q_d, dq);
  dq /= 2 * dt;
  // eps_q's rotation is in P_a; nu_d's in P_b, a small rotation apart.
  EXPECT_LT((dq - b.nu_d).norm(), 0.02 * b.nu_d.norm()) << (dq - b.nu_d).transpose();
  const Eigen::VectorXd dnu = (c.nu_d - a.nu_d) / (2 * dt);
  EXPECT_LT((dnu - b.nudot_d).norm(), 0.05 * b.nudot_d.norm() + 1e-3) << (dnu - b.nudot_d).transpose();
  // The desired wrench is filtered toward its input, the leg part zero.
  EXPECT_GT(b.tau_e_d(2), 0.5);
  EXPECT_LT(b.tau_e_d(2), 5.0);
  EXPECT_EQ(b.tau_e_d.tail(3).norm(), 0.0);
}

}  // namespace
}  // namespace fpr::control
