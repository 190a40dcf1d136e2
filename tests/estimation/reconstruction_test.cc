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

// A flight-like state: platform tilted up to 30 degrees, legs in 35-65
// degrees, everything moving.
struct FlightState {
  Eigen::VectorXd q, nu;
  Eigen::Matrix3d R_WP;
};
FlightState RandomFlightState(const model::RobotModel& m, std::mt19937& rng) {
  FlightState s;
  s.q.resize(m.nq());
  s.R_WP = FlightAttitude(rng, 30);
  const Eigen::Quaterniond q_WP(s.R_WP);
  s.q.head<3>() = Eigen::Vector3d(Uniform(rng, -2, 2), Uniform(rng, -2, 2), Uniform(rng, 0, 3));
  s.q.segment<4>(3) << q_WP.w(), q_WP.x(), q_WP.y(), q_WP.z();
  for (int i = 0; i < m.num_legs(); ++i) s.q(7 + i) = Uniform(rng, 35, 65) * kDeg;
  s.nu = test::RandomVelocity(m, rng, 0.5);
  return s;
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
      const FlightState state = RandomFlightState(m, rng);
      const Eigen::VectorXd& q = state.q;
      const Eigen::VectorXd& nu = state.nu;
      const Eigen::Matrix3d R_WP = state.R_WP;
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

// The velocity from the robot's geometry (issue 30) against the model's
// kinematics: from a known state, each drone's relative motion (p_PB, and
// v_PB_P by central differences of the model's p_WB in the leg's angle, not
// by the tangent formula under test) and its true v_WB_H give back its leg
// rate, v_WP_H (given w_WP_P) and, through (*)'s matrix built from that
// geometry (which must be the model's J in H), the platform's twist. Then the errors: a
// velocity error common to every drone goes to v_WP_H alone; differential
// errors never reach the leg rates taken from the relative motion, while
// eq. 6 (for n = 3, 9 equations in 9 unknowns) passes them to the leg rates.
TEST(Reconstruction, TheVelocityFromTheRobotsGeometry) {
  std::mt19937 rng(30);
  std::normal_distribution<double> noise(0, 0.05);  // 5 cm/s: the body velocity's slow error
  int checked = 0;
  double fkm_leg_rate_error = 0;
  for (const model::RobotModel& m : Robots()) {
    const int n = m.num_legs();
    model::ModelWorkspace ws(m), ws_h(m);
    FlatFrameVelocity fkm(m);
    for (int trial = 0; trial < 25; ++trial) {
      const FlightState state = RandomFlightState(m, rng);
      const Eigen::VectorXd& q = state.q;
      const Eigen::VectorXd& nu = state.nu;
      const Eigen::Matrix3d R_WP = state.R_WP;
      m.ComputeKinematics(q, ws);
      const Eigen::VectorXd v_WB = ws.J * nu;
      const Eigen::Matrix3d R_WH = FlatFrameRotation(R_WP);
      const Eigen::Matrix3d R_HP = R_WH.transpose() * R_WP;
      const Eigen::Vector3d v_WP_H = R_WH.transpose() * nu.head<3>();
      const Eigen::Vector3d w_WP_P = nu.segment<3>(3);
      Eigen::VectorXd p_PB(3 * n), v_PB_P(3 * n), v_WB_H(3 * n);
      Eigen::MatrixXd J_H = Eigen::MatrixXd::Zero(3 * n, m.nv());  // (*)'s rows, from the geometry
      for (int i = 0; i < n; ++i) {
        const auto& joint = m.description().joints[static_cast<std::size_t>(i)];
        p_PB.segment<3>(3 * i) = R_WP.transpose() * (ws.p_WB.segment<3>(3 * i) - q.head<3>());
        // B's motion in P when only its leg turns, from the model's geometry.
        constexpr double h = 1e-6;
        Eigen::VectorXd qh = q;
        qh(7 + i) += h;
        m.ComputeKinematics(qh, ws_h);
        const Eigen::Vector3d plus = ws_h.p_WB.segment<3>(3 * i);
        qh(7 + i) -= 2 * h;
        m.ComputeKinematics(qh, ws_h);
        const Eigen::Vector3d minus = ws_h.p_WB.segment<3>(3 * i);
        const Eigen::Vector3d dp_dtheta_P = R_WP.transpose() * (plus - minus) / (2 * h);
        v_PB_P.segment<3>(3 * i) = dp_dtheta_P * nu(6 + i);
        v_WB_H.segment<3>(3 * i) = R_WH.transpose() * v_WB.segment<3>(3 * i);
        J_H.block<3, 3>(3 * i, 0).setIdentity();
        J_H.block<3, 3>(3 * i, 3) = -R_HP * Skew(p_PB.segment<3>(3 * i));
        J_H.block<3, 1>(3 * i, 6 + i) = R_HP * dp_dtheta_P;

        EXPECT_NEAR(LegRate(joint, p_PB.segment<3>(3 * i), v_PB_P.segment<3>(3 * i)), nu(6 + i), 1e-7);
        EXPECT_LT((PlatformVelocityFromDrone(R_HP, w_WP_P, p_PB.segment<3>(3 * i), v_PB_P.segment<3>(3 * i),
                                             v_WB_H.segment<3>(3 * i)) -
                   v_WP_H)
                      .norm(),
                  1e-7);
      }
      // (*)'s matrix is the model's J with the platform at H's origin (what the agent has).
      Eigen::VectorXd q_H = q;
      const Eigen::Quaterniond q_HP(R_HP);
      q_H.head<3>().setZero();
      q_H.segment<4>(3) << q_HP.w(), q_HP.x(), q_HP.y(), q_HP.z();
      m.ComputeKinematics(q_H, ws_h);
      EXPECT_LT((ws_h.J - J_H).norm(), 1e-6);
      Eigen::Matrix<double, 6, 1> twist;
      ASSERT_TRUE(PlatformTwistGivenLegRates(J_H, v_WB_H, nu.tail(n), twist));
      EXPECT_LT((twist.head<3>() - v_WP_H).norm(), 1e-7);
      EXPECT_LT((twist.tail<3>() - w_WP_P).norm(), 1e-7);

      // A velocity error common to every drone: v_WP_H takes it whole, w_WP_P none of it.
      const Eigen::Vector3d common(noise(rng), noise(rng), noise(rng));
      Eigen::VectorXd v_err = v_WB_H;
      for (int i = 0; i < n; ++i) v_err.segment<3>(3 * i) += common;
      ASSERT_TRUE(PlatformTwistGivenLegRates(J_H, v_err, nu.tail(n), twist));
      EXPECT_LT((twist.head<3>() - v_WP_H - common).norm(), 1e-9);
      EXPECT_LT((twist.tail<3>() - w_WP_P).norm(), 1e-9);
      // Each drone's own error: given w, the drones' estimates of v_WP_H
      // differ by the differences of their errors, and their mean is off by
      // the mean error only. Eq. 6 moves the leg rates; the relative motion
      // does not depend on v_WB at all.
      Eigen::Vector3d mean_estimate = Eigen::Vector3d::Zero(), mean_error = Eigen::Vector3d::Zero();
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d e(noise(rng), noise(rng), noise(rng));
        v_err.segment<3>(3 * i) = v_WB_H.segment<3>(3 * i) + e;
        mean_error += e / n;
        mean_estimate += PlatformVelocityFromDrone(R_HP, w_WP_P, p_PB.segment<3>(3 * i), v_PB_P.segment<3>(3 * i),
                                                   v_err.segment<3>(3 * i)) /
                         n;
      }
      EXPECT_LT((mean_estimate - v_WP_H - mean_error).norm(), 1e-7);
      Eigen::VectorXd nu_err(m.nv());
      ASSERT_TRUE(fkm.Compute(R_HP, q.tail(n), v_err, nu_err).ok());
      fkm_leg_rate_error += (nu_err.tail(n) - nu.tail(n)).norm() / std::sqrt(static_cast<double>(n));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 100);
  // 5 cm/s per drone through eq. 6 reaches the leg rates (about 0.05 / leg length rad/s).
  const double mean_fkm = fkm_leg_rate_error / checked;
  std::printf("5 cm/s per drone: eq. 6's leg-rate error %.3f rad/s RMS (relative motion: 0)\n", mean_fkm);
  EXPECT_GT(mean_fkm, 0.01);
}

// Three drones in a line cannot fix the platform's rotation about that line.
TEST(Reconstruction, CollinearDronesDoNotFixTheTwist) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(9, 9);
  for (int i = 0; i < 3; ++i) {
    J.block<3, 3>(3 * i, 0).setIdentity();
    J.block<3, 3>(3 * i, 3) = -Skew(Eigen::Vector3d(1.0 + i, 0, 0));
    J(3 * i + 2, 6 + i) = 0.5;
  }
  const Eigen::VectorXd v = Eigen::VectorXd::Ones(9), thetadot = Eigen::VectorXd::Zero(3);
  Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Constant(7);
  EXPECT_FALSE(PlatformTwistGivenLegRates(J, v, thetadot, twist));
  EXPECT_TRUE((twist.array() == 7.0).all()) << "untouched";
  EXPECT_FALSE(PlatformTwistGivenLegRates(J.topLeftCorner(6, 8), v.head(6), thetadot.head(2), twist));
  // Off the line (the third drone moved), it does.
  J.block<3, 3>(6, 3) = -Skew(Eigen::Vector3d(3, 1, 0));
  EXPECT_TRUE(PlatformTwistGivenLegRates(J, v, thetadot, twist));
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
