#include "fpr/common/pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace fpr {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Quaterniond RandomUnitQuaternion(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  return Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
}

// Elementary rotations written out by hand: an independent reference for eq. (24).
Eigen::Matrix3d Rx(double a) {
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return R;
}
Eigen::Matrix3d Ry(double a) {
  Eigen::Matrix3d R;
  R << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return R;
}
Eigen::Matrix3d Rz(double a) {
  Eigen::Matrix3d R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}

TEST(Skew, MatchesCrossProduct) {
  const Eigen::Vector3d v(0.3, -1.2, 2.5);
  const Eigen::Vector3d w(-0.7, 0.4, 1.1);
  EXPECT_LT((Skew(v) * w - v.cross(w)).norm(), 1e-15);
  EXPECT_LT((Skew(v) + Skew(v).transpose()).norm(), 1e-15);
}

TEST(Pose, InverseComposesToIdentityAndMatchesGeneralInverse) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int k = 0; k < 50; ++k) {
    const Pose X_AB = PoseFromPositionQuaternion({u(rng), u(rng), u(rng)}, RandomUnitQuaternion(rng));
    const Pose X_BA = Inverse(X_AB);
    EXPECT_LT((Compose(X_AB, X_BA).matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-14);
    EXPECT_LT((X_BA.matrix() - X_AB.matrix().inverse()).norm(), 1e-13);
  }
}

TEST(Pose, ComposeCancelsAdjacentFrames) {
  // A point fixed in C, mapped to A directly and through B.
  std::mt19937 rng(2);
  const Pose X_AB = PoseFromPositionQuaternion({1, 2, 3}, RandomUnitQuaternion(rng));
  const Pose X_BC = PoseFromPositionQuaternion({-0.5, 0.1, 0.7}, RandomUnitQuaternion(rng));
  const Eigen::Vector3d p_C(0.2, -0.3, 0.4);
  EXPECT_LT((Compose(X_AB, X_BC) * p_C - X_AB * (X_BC * p_C)).norm(), 1e-14);
}

TEST(Pose, PositionQuaternionRoundTripIsUniqueWithPositiveW) {
  std::mt19937 rng(3);
  for (int k = 0; k < 50; ++k) {
    Eigen::Quaterniond q = RandomUnitQuaternion(rng);
    const Eigen::Vector3d p(k * 0.1, -k * 0.2, 0.5);
    const PositionQuaternion pq = ToPositionQuaternion(PoseFromPositionQuaternion(p, q));
    EXPECT_GE(pq.q.w(), 0.0);
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    EXPECT_LT((pq.q.coeffs() - q.coeffs()).norm(), 1e-14);
    EXPECT_LT((pq.p - p).norm(), 1e-15);
  }
}

TEST(Pose, FromPositionQuaternionNormalizesAndRejectsZero) {
  const Pose X = PoseFromPositionQuaternion(Eigen::Vector3d::Zero(), Eigen::Quaterniond(2, 0, 0, 0));
  EXPECT_LT((X.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_THROW(PoseFromPositionQuaternion(Eigen::Vector3d::Zero(), Eigen::Quaterniond(0, 0, 0, 0)),
               std::invalid_argument);
}

TEST(QuaternionExp, MatchesAngleAxisForAllAngles) {
  std::mt19937 rng(4);
  for (double angle : {0.0, 1e-12, 1e-6, 1e-4, 0.3, 1.0, 2.5, kPi - 1e-9, kPi}) {
    const Eigen::Vector3d axis = RandomUnitQuaternion(rng).vec().normalized();
    const Eigen::Quaterniond expected(Eigen::AngleAxisd(angle, axis));
    const Eigen::Quaterniond q = QuaternionExp(angle * axis);
    EXPECT_LT(q.angularDistance(expected), 1e-12) << "angle " << angle;
    EXPECT_NEAR(q.norm(), 1.0, 1e-15) << "angle " << angle;
  }
}

TEST(QuaternionLog, InvertsExpAndPicksTheShortestRotation) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 200; ++k) {
    Eigen::Vector3d v(u(rng), u(rng), u(rng));
    v *= (k % 4 == 0 ? 1e-7 : kPi * 0.999) * u(rng) / std::max(v.norm(), 1e-300);
    const Eigen::Quaterniond q = QuaternionExp(v);
    EXPECT_LT((QuaternionLog(q) - v).norm(), 1e-10);
    // -q is the same rotation: same log.
    EXPECT_LT((QuaternionLog(Eigen::Quaterniond(-q.coeffs())) - v).norm(), 1e-10);
  }
  // A rotation by 3/2 pi about z is a rotation by -pi/2.
  const Eigen::Vector3d log = QuaternionLog(Eigen::Quaterniond(Eigen::AngleAxisd(1.5 * kPi, Eigen::Vector3d::UnitZ())));
  EXPECT_LT((log - Eigen::Vector3d(0, 0, -kPi / 2)).norm(), 1e-12);
}

TEST(RollPitchYaw, RotationIsRzRyRxOfEquation24) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d rpy(u(rng), 0.5 * u(rng), u(rng));
    EXPECT_LT((RotationFromRollPitchYaw(rpy) - Rz(rpy.z()) * Ry(rpy.y()) * Rx(rpy.x())).norm(), 1e-14);
  }
}

TEST(RollPitchYaw, ExtractionInvertsConstructionInsideTheChart) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d rpy(kPi * u(rng) * 0.999, 0.5 * kPi * u(rng) * 0.999, kPi * u(rng) * 0.999);
    const Eigen::Vector3d back = RollPitchYawFromRotation(RotationFromRollPitchYaw(rpy));
    EXPECT_LT((back - rpy).norm(), 1e-9) << rpy.transpose();
  }
}

TEST(RollPitchYaw, GimbalLockStillReproducesTheRotation) {
  for (double pitch : {kPi / 2, -kPi / 2}) {
    const Eigen::Matrix3d R = RotationFromRollPitchYaw({0.4, pitch, -1.1});
    const Eigen::Vector3d rpy = RollPitchYawFromRotation(R);
    EXPECT_DOUBLE_EQ(rpy.x(), 0.0);
    EXPECT_LT((RotationFromRollPitchYaw(rpy) - R).norm(), 1e-9);
  }
}

TEST(FlatFrame, XIsTheHorizontalProjectionOfTheBodyX) {
  std::mt19937 rng(8);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Matrix3d R_WA = RandomUnitQuaternion(rng).toRotationMatrix();
    const Eigen::Matrix3d R_WF = FlatFrameRotation(R_WA);
    Eigen::Vector3d x_proj = R_WA.col(0);
    x_proj.z() = 0.0;
    EXPECT_LT((R_WF.col(0) - x_proj.normalized()).norm(), 1e-12);
    EXPECT_LT((R_WF.col(2) - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
    // Eq. (23): the attitude in the flat frame is Ry(pitch) Rx(roll), with the same roll and pitch.
    const Eigen::Vector3d rpy = RollPitchYawFromRotation(R_WA);
    EXPECT_LT((TiltInFlatFrame(R_WA) - Ry(rpy.y()) * Rx(rpy.x())).norm(), 1e-12);
    const Eigen::Vector3d rpy_flat = RollPitchYawFromRotation(TiltInFlatFrame(R_WA));
    EXPECT_NEAR(rpy_flat.x(), rpy.x(), 1e-12);
    EXPECT_NEAR(rpy_flat.y(), rpy.y(), 1e-12);
    EXPECT_NEAR(rpy_flat.z(), 0.0, 1e-12);
  }
}

TEST(RotationAngleBetween, IsTheGeodesicDistance) {
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond b = a * Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  EXPECT_NEAR(RotationAngleBetween(a, b), 0.7, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(a, Eigen::Quaterniond(-a.coeffs())), 0.0, 1e-12);
}

// The SO(3) Jacobians against central differences of exp and log, at small,
// medium and large angles (the series branch and the closed forms).
TEST(SO3Jacobians, MatchFiniteDifferences) {
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0, 1);
  for (double angle : {1e-7, 1e-3, 0.4, 1.5, 3.0}) {
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d phi = angle * Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      const Eigen::Quaterniond q = QuaternionExp(phi);
      Eigen::Matrix3d J_r_fd, J_linv_fd;
      const double h = 1e-6;
      for (int c = 0; c < 3; ++c) {
        const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(c);
        // exp(phi + d) = exp(phi) exp(J_r d): J_r d = log(exp(phi)^-1 exp(phi + d)).
        J_r_fd.col(c) = (QuaternionLog(q.conjugate() * QuaternionExp(phi + d)) -
                         QuaternionLog(q.conjugate() * QuaternionExp(phi - d))) /
                        (2 * h);
        // log(exp(d) exp(phi)) = phi + J_l^-1 d.
        J_linv_fd.col(c) = (QuaternionLog(QuaternionExp(d) * q) - QuaternionLog(QuaternionExp(-d) * q)) / (2 * h);
      }
      EXPECT_LT((SO3RightJacobian(phi) - J_r_fd).cwiseAbs().maxCoeff(), 1e-8) << "angle " << angle;
      EXPECT_LT((SO3LeftJacobianInverse(phi) - J_linv_fd).cwiseAbs().maxCoeff(), 1e-7) << "angle " << angle;
    }
  }
}

}  // namespace
}  // namespace fpr
