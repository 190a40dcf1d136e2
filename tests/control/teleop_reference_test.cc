// The operator's reference filter (eq. 27) keeps the robot file's leg-angle
// limits at run time, whatever the operator asks (the filter's derivatives
// are checked in control_law_test).
#include "fpr/control/teleop_reference.h"

#include <gtest/gtest.h>

#include "../support/random_robot.h"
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

}  // namespace
}  // namespace fpr::control
