// The judges of an estimator, against independent references: chi-square
// quantiles from the tables, a known lag, a known NEES, angle wrapping.
#include "fpr/estimation/consistency.h"

#include <gtest/gtest.h>

#include <cmath>

namespace fpr::estimation {
namespace {

// Chi-square table values (Abramowitz and Stegun, table 26.8): the mean of N
// chi-square(dof) variables is chi-square(N dof) / N.
TEST(Consistency, ChiSquareBoundsMatchTheTables) {
  const ChiSquareBounds b6 = MeanChiSquareBounds(6, 1);  // chi2(6): 1.2373, 14.4494
  EXPECT_NEAR(b6.lower, 1.2373, 0.03 * 1.2373);          // the approximation's worst case here
  EXPECT_NEAR(b6.upper, 14.4494, 0.001 * 14.4494);
  const ChiSquareBounds b = MeanChiSquareBounds(3, 20);  // chi2(60): 40.4817, 83.2977
  EXPECT_NEAR(b.lower, 40.4817 / 20, 1e-3 * 40.4817 / 20);
  EXPECT_NEAR(b.upper, 83.2977 / 20, 1e-3 * 83.2977 / 20);
}

TEST(Consistency, NeesOfAKnownErrorAndANonPositiveCovariance) {
  Matrix6d P = Matrix6d::Identity() * 4;
  Eigen::Matrix<double, 6, 1> e = Eigen::Matrix<double, 6, 1>::Constant(2);
  EXPECT_NEAR(NormalizedErrorSquared(e, P), 6.0, 1e-12);
  P(0, 0) = -1;
  EXPECT_TRUE(std::isinf(NormalizedErrorSquared(e, P)));
}

TEST(Consistency, BestTimeShiftFindsAKnownLag) {
  // The estimate shows the truth 30 ms late.
  std::vector<TimeNs> t;
  std::vector<Eigen::Vector3d> est;
  const auto truth = [](TimeNs s) {
    const double x = SecondsFromNs(s);
    return Eigen::Vector3d(std::sin(3 * x), std::cos(2 * x), 0.5 * x);
  };
  for (int k = 0; k < 500; ++k) {
    t.push_back(NsFromSeconds(0.5 + 0.01 * k));
    est.push_back(truth(t.back() - NsFromSeconds(0.03)));
  }
  EXPECT_NEAR(BestTimeShift(t, est, truth), 0.03, 1e-3);
}

TEST(Consistency, AxisErrorsWrapTheAnglesAndRmseIsPerAxis) {
  const Pose truth = PoseFromPositionQuaternion(
      Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond(Eigen::AngleAxisd(179 * kDeg, Eigen::Vector3d::UnitZ())));
  const Pose estimate = PoseFromPositionQuaternion(
      Eigen::Vector3d(1.1, 2, 2.9), Eigen::Quaterniond(Eigen::AngleAxisd(-179 * kDeg, Eigen::Vector3d::UnitZ())));
  const Eigen::Matrix<double, 6, 1> e = AxisErrors(estimate, truth);
  EXPECT_NEAR(e(0), 0.1, 1e-12);
  EXPECT_NEAR(e(2), -0.1, 1e-12);
  EXPECT_NEAR(e(5), 2 * kDeg, 1e-9);  // across +-180, not -358 degrees
  PoseRmse r;
  EXPECT_EQ(r.Value().norm(), 0.0);
  r.Add(e);
  r.Add(-3 * e);
  EXPECT_EQ(r.n, 2);
  EXPECT_NEAR(r.Value()(0), std::sqrt((0.01 + 0.09) / 2), 1e-12);
}

}  // namespace
}  // namespace fpr::estimation
