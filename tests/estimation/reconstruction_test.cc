// Reconstruction (eq. 22-26) against the model's own geometry: from a known
// robot state, what each quadrotor would measure (X_PB, its roll and pitch,
// its body velocity) must give back the leg angles, the platform's roll and
// pitch, X_HB, v_WB_H and, by the FKM, the robot velocity in H.
#include "fpr/estimation/reconstruction.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "../support/random_robot.h"

namespace fpr::estimation {
namespace {

double Uniform(std::mt19937& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

Eigen::Matrix3d FlightAttitude(std::mt19937& rng, double max_tilt_deg) {
  return RotationFromRollPitchYaw(Eigen::Vector3d(Uniform(rng, -max_tilt_deg, max_tilt_deg) * kDeg,
                                                  Uniform(rng, -max_tilt_deg, max_tilt_deg) * kDeg,
                                                  Uniform(rng, -180, 180) * kDeg));
}

std::vector<model::RobotModel> Robots() {
  std::mt19937 rng(5);
  std::vector<model::RobotModel> robots;
  robots.emplace_back(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")));
  robots.emplace_back(model::LoadRobotDescription(test::SourcePath("data/robots/square-4leg.yaml")));
  for (int n : {3, 5}) robots.emplace_back(test::RandomRobot(n, rng));  // tilted axes
  return robots;
}

TEST(Reconstruction, GivesBackTheRobotStateAtManyConfigurations) {
  std::mt19937 rng(12);
  int checked = 0;
  for (const model::RobotModel& m : Robots()) {
    const int n = m.num_legs();
    model::ModelWorkspace ws(m);
    FlatFrameVelocity fkm(m);
    for (int trial = 0; trial < 25; ++trial) {
      // A flight-like state: platform tilted up to 30 degrees, legs in 35-65 degrees.
      Eigen::VectorXd q(m.nq());
      const Eigen::Matrix3d R_WP = FlightAttitude(rng, 30);
      const Eigen::Quaterniond q_WP(R_WP);
      q.head<3>() = Eigen::Vector3d(Uniform(rng, -2, 2), Uniform(rng, -2, 2), Uniform(rng, 0, 3));
      q.segment<4>(3) << q_WP.w(), q_WP.x(), q_WP.y(), q_WP.z();
      for (int i = 0; i < n; ++i) q(7 + i) = Uniform(rng, 35, 65) * kDeg;
      const Eigen::VectorXd nu = test::RandomVelocity(m, rng, 0.5);
      m.ComputeKinematics(q, ws);
      const Eigen::VectorXd v_WB = ws.J * nu;
      // H: the platform's flat frame, R_WH = Rz(yaw of P).
      const Eigen::Matrix3d R_WH = FlatFrameRotation(R_WP);
      Eigen::VectorXd v_WB_H(3 * n);
      for (int i = 0; i < n; ++i) {
        const auto& joint = m.description().joints[static_cast<std::size_t>(i)];
        // What quadrotor i has on board: X_PB from vision + filter, its own
        // attitude (any yaw, tilt up to 30 degrees) and body velocity.
        const Eigen::Matrix3d R_WB = FlightAttitude(rng, 30);
        Pose X_PB = Pose::Identity();
        X_PB.linear() = R_WP.transpose() * R_WB;
        X_PB.translation() = R_WP.transpose() * (ws.p_WB.segment<3>(3 * i) - q.head<3>());
        const Eigen::Vector3d rpy_B = RollPitchYawFromRotation(R_WB);
        const Eigen::Vector3d v_B = R_WB.transpose() * v_WB.segment<3>(3 * i);

        // Eq. 22, and the general-axis form.
        EXPECT_NEAR(LegAngle(joint, X_PB.translation()), q(7 + i), 1e-12);
        // Eq. 23-24.
        const Eigen::Vector2d rp = PlatformRollPitch(rpy_B.x(), rpy_B.y(), X_PB.linear());
        const Eigen::Vector3d rpy_P = RollPitchYawFromRotation(R_WP);
        EXPECT_NEAR(rp.x(), rpy_P.x(), 1e-12);
        EXPECT_NEAR(rp.y(), rpy_P.y(), 1e-12);
        // Eq. 25: X_HB = X_HW X_WB with the origin at P.
        const Pose X_HB = BodyInPlatformFlatFrame(rp, X_PB);
        EXPECT_LT((X_HB.linear() - R_WH.transpose() * R_WB).norm(), 1e-12);
        EXPECT_LT((X_HB.translation() - R_WH.transpose() * (ws.p_WB.segment<3>(3 * i) - q.head<3>())).norm(), 1e-12);
        // Eq. 26.
        v_WB_H.segment<3>(3 * i) = VelocityInPlatformFlatFrame(X_HB, v_B);
        EXPECT_LT((v_WB_H.segment<3>(3 * i) - R_WH.transpose() * v_WB.segment<3>(3 * i)).norm(), 1e-12);
      }
      // The FKM in H: v_WP in H, w_WP_P and the leg rates unchanged.
      Eigen::VectorXd nu_H(m.nv());
      const Eigen::Matrix3d R_HP = R_WH.transpose() * R_WP;
      const model::FkmResult r = fkm.Compute(R_HP, q.tail(n), v_WB_H, nu_H);
      ASSERT_TRUE(r.ok());
      EXPECT_LT((nu_H.head<3>() - R_WH.transpose() * nu.head<3>()).norm(), 1e-9);
      EXPECT_LT((nu_H.tail(3 + n) - nu.tail(3 + n)).norm(), 1e-9);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 100);
}

TEST(Reconstruction, Equation22AsPrintedAgreesForTheStandardAxis) {
  // The prototype's axes are the standard z_P x r_i: the arccos form of eq. 22
  // and the model's angle agree on (0, pi).
  const model::RobotModel m(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")));
  model::ModelWorkspace ws(m);
  for (double theta_deg : {5.0, 35.0, 50.0, 65.0, 120.0}) {
    Eigen::VectorXd q = m.NominalConfiguration();
    q.tail(3).setConstant(theta_deg * kDeg);
    m.ComputeIgm(q, ws);
    for (int i = 0; i < 3; ++i) {
      const auto& joint = m.description().joints[static_cast<std::size_t>(i)];
      const Eigen::Vector3d p_PB = ws.p_WB.segment<3>(3 * i);  // platform at the origin, level
      EXPECT_NEAR(LegAngleEquation22(joint.p_PA, p_PB), theta_deg * kDeg, 1e-12);
      EXPECT_NEAR(LegAngle(joint, p_PB), theta_deg * kDeg, 1e-12);
    }
  }
}

TEST(Reconstruction, NoisyRelativePosesGiveProportionateErrors) {
  // 1 cm and 1 degree on X_PB (the filter's order of magnitude) move the leg
  // angle by 1 cm / leg length and the platform tilt by about 1 degree.
  const model::RobotModel m(model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml")));
  model::ModelWorkspace ws(m);
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 1);
  double leg_sq = 0, tilt_sq = 0;
  const int N = 2000;
  const Eigen::VectorXd q = m.NominalConfiguration();
  m.ComputeIgm(q, ws);
  const auto& joint = m.description().joints[0];
  for (int k = 0; k < N; ++k) {
    const Eigen::Matrix3d R_WB = FlightAttitude(rng, 20);
    Pose X_PB = Pose::Identity();
    X_PB.linear() = R_WB * QuaternionExp(kDeg * Eigen::Vector3d(noise(rng), noise(rng), noise(rng))).toRotationMatrix();
    X_PB.translation() = ws.p_WB.head<3>() + 0.01 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const Eigen::Vector3d rpy_B = RollPitchYawFromRotation(R_WB);
    leg_sq += std::pow(LegAngle(joint, X_PB.translation()) - q(7), 2);
    tilt_sq += PlatformRollPitch(rpy_B.x(), rpy_B.y(), X_PB.linear()).squaredNorm() / 2;
  }
  const double leg_rms_deg = std::sqrt(leg_sq / N) / kDeg, tilt_rms_deg = std::sqrt(tilt_sq / N) / kDeg;
  std::printf("1 cm / 1 deg on X_PB: leg angle RMS %.2f deg, platform roll/pitch RMS %.2f deg\n", leg_rms_deg,
              tilt_rms_deg);
  const double l = m.description().leg_length;
  // Only the in-plane component across the leg moves theta: 0.01 m / l.
  EXPECT_NEAR(leg_rms_deg, 0.01 / l / kDeg, 0.15 * 0.01 / l / kDeg);
  EXPECT_NEAR(tilt_rms_deg, 1.0, 0.25);
}

}  // namespace
}  // namespace fpr::estimation
