// The relative-pose measurement (eq. 14-15): the composition against the
// paper's own form of it, and the first-order covariance against sampling.
#include "fpr/estimation/relative_pose_measurement.h"

#include <gtest/gtest.h>

#include <random>

namespace fpr::estimation {
namespace {

Pose RandomPose(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0, 1);
  return PoseFromPositionQuaternion(scale * Eigen::Vector3d(n(rng), n(rng), n(rng)),
                                    Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)));
}

// [dp (P), dtheta (B)] of `X` against `X_ref`: the module's convention.
Eigen::Matrix<double, 6, 1> ErrorOf(const Pose& X, const Pose& X_ref) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = X.translation() - X_ref.translation();
  e.tail<3>() = QuaternionLog(Eigen::Quaterniond(X_ref.linear()).conjugate() * Eigen::Quaterniond(X.linear()));
  return e;
}

TEST(RelativePoseMeasurement, ComposesEquation14AndPropagatesTheCovariance) {
  std::mt19937 rng(3);
  const Pose X_BC = RandomPose(rng, 0.1), X_PM = RandomPose(rng, 0.05), X_CM = RandomPose(rng, 1.0);
  Matrix6d A = Matrix6d::Random();
  const Matrix6d cov_CM = 1e-6 * (A * A.transpose() + Matrix6d::Identity());
  const RelativePose m = RelativePoseFromMarker(X_CM, cov_CM, X_BC, X_PM);
  // X_PB = X_PM X_MC X_CB, i.e. ^iT_p = (^CT_i)^-1 ^CT_M (^pT_M)^-1 inverted (eq. 14-15).
  // The paper's ^{C_i}T_i is the body in the camera frame, X_CB = X_BC^-1.
  const Pose paper_iTp = Compose(Compose(X_BC, X_CM), Inverse(X_PM));
  EXPECT_LT((m.X_PB.matrix() - Inverse(paper_iTp).matrix()).norm(), 1e-12);
  // Covariance against sampling of the marker pose error [w (M), v (C)].
  const Eigen::LLT<Matrix6d> L(cov_CM);
  std::normal_distribution<double> n(0, 1);
  Matrix6d sample = Matrix6d::Zero();
  const int N = 20000;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, 6, 1> z;
    for (int k = 0; k < 6; ++k) z(k) = n(rng);
    const Eigen::Matrix<double, 6, 1> d = L.matrixL() * z;
    Pose X = X_CM;
    X.linear() = X_CM.linear() * QuaternionExp(d.head<3>()).toRotationMatrix();
    X.translation() += d.tail<3>();
    const Eigen::Matrix<double, 6, 1> e = ErrorOf(RelativePoseFromMarker(X, cov_CM, X_BC, X_PM).X_PB, m.X_PB);
    sample += e * e.transpose() / N;
  }
  EXPECT_LT((sample - m.covariance).norm() / m.covariance.norm(), 0.05);
}

}  // namespace
}  // namespace fpr::estimation
