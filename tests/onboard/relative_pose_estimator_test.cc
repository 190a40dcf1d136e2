// One drone's onboard estimation (marker tracker, eq. 14-15, the filter) on
// rendered frames: the planar ambiguity is settled by the filter's
// gyro-propagated prediction at the frame's exposure, not by the last
// trusted pose, which a gap and a turn have made stale.
#include "fpr/onboard/relative_pose_estimator.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "../support/marker_scenes.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/marker_tracker.h"

namespace fpr::onboard {
namespace {

// The marker facing the camera (its z against the optical axis), tilted by
// tilt_deg about the camera's x axis, at p.
Pose Facing(double tilt_deg, const Eigen::Vector3d& p) {
  Pose X = Pose::Identity();
  X.linear() = (Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(tilt_deg * kDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = p;
  return X;
}

double RotationError(const Pose& a, const Pose& b) {
  return RotationAngleBetween(Eigen::Quaterniond(a.linear()), Eigen::Quaterniond(b.linear()));
}

TEST(RelativePoseEstimator, AfterAGapAndATurnTheFiltersPredictionChoosesTheAmbiguousSolution) {
  const vision::CameraModel camera = test::ShippedCamera();
  const vision::MarkerSpec marker{"aruco:ARUCO_MIP_36h12", 0, 0.109, ""};
  const synth::MarkerRenderer renderer(camera, vision::MakeMarkerBitmap(marker), marker.size);
  // Camera = body, marker = platform: X_PB = X_CM^-1.
  const Pose I = Pose::Identity();
  // Seen at t = 0; then 1 s without the marker while the body turns 20
  // degrees about the camera's x axis at a constant rate; seen again.
  const Pose X_CM0 = Facing(10, Eigen::Vector3d(0, 0.35, 2.2));
  const double turn = 20 * kDeg;
  const Eigen::Vector3d w_CB(-turn, 0, 0);  // rad/s over 1 s: R_C0C1 = exp(-turn x)
  Pose X_C1C0 = Pose::Identity();
  X_C1C0.linear() = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Pose X_CM1 = Compose(X_C1C0, X_CM0);
  int stale_wrong = 0, predicted_wrong = 0, measured = 0;
  const int trials = 40;
  for (int k = 0; k < trials; ++k) {
    synth::RenderOptions r;
    r.noise_sigma = 8;
    r.seed = 100 + static_cast<std::uint64_t>(k);
    const cv::Mat frame0 = renderer.Render(X_CM0, r);
    r.seed = 1000 + static_cast<std::uint64_t>(k);
    const cv::Mat frame1 = renderer.Render(X_CM1, r);
    // The estimator: gyro through the gap, the second frame at t = 1 s.
    RelativePoseEstimator estimator(camera, marker, I, I);
    estimator.AddGyro(0, Eigen::Vector3d::Zero());
    ASSERT_TRUE(estimator.AddFrame(0, frame0).measured);
    for (TimeNs t = 4'000'000; t <= 1'000'000'000; t += 4'000'000) estimator.AddGyro(t, w_CB);
    const FrameResult got = estimator.AddFrame(1'000'000'000, frame1);
    // The tracker alone, whose prior is the last trusted pose (X_CM0).
    vision::MarkerTracker tracker(camera, marker);
    ASSERT_TRUE(tracker.Process(frame0));
    const auto stale = tracker.Process(frame1);
    if (!got.measured || !stale) continue;
    ++measured;
    stale_wrong += RotationError(stale->X_CM, X_CM1) > 5 * kDeg;
    predicted_wrong += RotationError(Inverse(got.measured->X_PB), X_CM1) > 5 * kDeg;
  }
  std::printf(
      "after a 1 s gap and a 20 degree turn, %d frames: wrong solution %d with the last pose as prior, "
      "%d with the filter's prediction\n",
      measured, stale_wrong, predicted_wrong);
  EXPECT_GT(measured, trials / 2);
  EXPECT_GT(stale_wrong, 0);  // the case is a real test: the stale prior fails on it
  EXPECT_EQ(predicted_wrong, 0);
}

}  // namespace
}  // namespace fpr::onboard
