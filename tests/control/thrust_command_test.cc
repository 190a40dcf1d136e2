// The conversions of eq. 29-30 (round trips and the saturation policy) and
// the thrust curve (PX4's THR_MDL_FAC).
#include "fpr/control/thrust_command.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../support/random_robot.h"
#include "fpr/common/pose.h"

namespace fpr::control {
namespace {

TEST(AttitudeThrust, Equation29GivesTheForceBackWithTheDesiredYaw) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const ThrustLimits limits;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d f(4 * u(rng), 4 * u(rng), 10 + 2 * u(rng));  // below 36 degrees, 8-14 N
    const double yaw = M_PI * u(rng);
    const AttitudeThrust a = AttitudeThrustFromForce(f, yaw, limits);
    ASSERT_FALSE(a.saturated()) << f.transpose();
    EXPECT_LT((a.q_FB * Eigen::Vector3d::UnitZ() * a.thrust_n - f).norm(), 1e-12);
    EXPECT_NEAR(std::remainder(RollPitchYawFromRotation(a.q_FB.toRotationMatrix()).z() - yaw, 2 * M_PI), 0, 1e-12);
  }
}

TEST(AttitudeThrust, SaturationKeepsTheVerticalComponentAndIsFlagged) {
  const ThrustLimits limits;  // 0.5-26 N, 45 degrees
  // Too tilted: the vertical component kept, the tilt at the limit.
  AttitudeThrust a = AttitudeThrustFromForce(Eigen::Vector3d(10, 0, 5), 0, limits);
  EXPECT_TRUE(a.tilt_limited);
  EXPECT_FALSE(a.thrust_limited);
  const Eigen::Vector3d f = a.q_FB * Eigen::Vector3d::UnitZ() * a.thrust_n;
  EXPECT_NEAR(f.z(), 5, 1e-12);
  EXPECT_NEAR(std::atan2(f.head<2>().norm(), f.z()), limits.max_tilt_rad, 1e-12);
  // Too strong: the direction kept, the magnitude at the limit.
  a = AttitudeThrustFromForce(Eigen::Vector3d(3, 4, 30), 0, limits);
  EXPECT_TRUE(a.thrust_limited);
  EXPECT_FALSE(a.tilt_limited);
  EXPECT_EQ(a.thrust_n, 26);
  EXPECT_LT(((a.q_FB * Eigen::Vector3d::UnitZ()) - Eigen::Vector3d(3, 4, 30).normalized()).norm(), 1e-12);
  // Downwards: the minimum thrust, straight up.
  a = AttitudeThrustFromForce(Eigen::Vector3d(1, 0, -3), 0, limits);
  EXPECT_TRUE(a.tilt_limited);
  EXPECT_EQ(a.thrust_n, 0.5);
  EXPECT_LT(((a.q_FB * Eigen::Vector3d::UnitZ()) - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(AttitudeThrust, Equation30ShiftsTheYawAndKeepsRollAndPitch) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d rpy(0.5 * u(rng), 0.5 * u(rng), M_PI * u(rng));
    const Eigen::Quaterniond q_FB_d(RotationFromRollPitchYaw(rpy));
    const double yaw_F = M_PI * u(rng), yaw_O = M_PI * u(rng);
    const Eigen::Quaterniond q_OB_d = AttitudeInOnboardFrame(q_FB_d, yaw_O, yaw_F);
    const Eigen::Vector3d rpy_O = RollPitchYawFromRotation(q_OB_d.toRotationMatrix());
    EXPECT_NEAR(rpy_O.x(), rpy.x(), 1e-12);
    EXPECT_NEAR(rpy_O.y(), rpy.y(), 1e-12);
    // Eq. 30: yaw_d_O = yaw_O + (yaw_d_F - yaw_F).
    EXPECT_NEAR(std::remainder(rpy_O.z() - (yaw_O + rpy.z() - yaw_F), 2 * M_PI), 0, 1e-12);
    // And back: O to F is the same correction the other way.
    EXPECT_LT(RotationAngleBetween(AttitudeInOnboardFrame(q_OB_d, yaw_F, yaw_O), q_FB_d), 1e-12);
  }
}

TEST(ThrustCurve, RoundTripsAndClamps) {
  for (double k : {0.0, 0.3, 1.0}) {
    const ThrustCurve c{26.0, k};
    for (double u = 0; u <= 1.0; u += 0.05) EXPECT_NEAR(c.Normalized(c.Newtons(u)), u, 1e-12) << k;
    EXPECT_EQ(c.Newtons(1.0), 26.0);
    EXPECT_EQ(c.Normalized(40.0), 1.0);
    EXPECT_EQ(c.Normalized(-1.0), 0.0);
  }
  // PX4's model: with k = 0.5, half the command gives 0.375 of the thrust.
  EXPECT_NEAR((ThrustCurve{26.0, 0.5}.Newtons(0.5)), 0.375 * 26.0, 1e-12);
}

}  // namespace
}  // namespace fpr::control
