// The pieces of the control law on their own: the pose error eps_q (against
// its definition and finite differences), the conversions of eq. 29-30 (round
// trips and the saturation policy), and the thrust curve.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../support/random_robot.h"
#include "fpr/common/pose.h"
#include "fpr/control/impedance_controller.h"
#include "fpr/control/teleop_reference.h"
#include "fpr/control/thrust_command.h"

namespace fpr::control {
namespace {

TEST(PoseError, IsDesiredMinusCurrentOnEveryCoordinate) {
  const model::RobotModel model(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")));
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1);
  Eigen::VectorXd eps(model.nv());
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = test::RandomConfiguration(model, rng);
    PoseError(q, q, eps);
    EXPECT_LT(eps.norm(), 1e-12);
    // q_d = q "+" delta (the model's exact integration on SO(3)): eps_q = delta.
    Eigen::VectorXd delta(model.nv());
    for (int k = 0; k < model.nv(); ++k) delta(k) = 0.3 * n(rng);
    Eigen::VectorXd q_d(model.nq());
    model.Integrate(q, delta, 1.0, q_d);
    PoseError(q_d, q, eps);
    EXPECT_LT((eps - delta).norm(), 1e-12) << trial;
  }
  // Defined for large rotations too: the angle between the attitudes.
  Eigen::VectorXd q = model.NominalConfiguration(), q_d = q;
  const Eigen::Quaterniond r(Eigen::AngleAxisd(170 * kDeg, Eigen::Vector3d(1, 2, 3).normalized()));
  q_d.segment<4>(3) << r.w(), r.x(), r.y(), r.z();
  PoseError(q_d, q, eps);
  EXPECT_NEAR(eps.segment<3>(3).norm(), 170 * kDeg, 1e-12);
}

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
