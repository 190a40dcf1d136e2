#include "fpr/vision/marker_pose.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "fpr/io/camera_io.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/marker_detector.h"

namespace fpr::vision {
namespace {

CameraModel Camera() {
  return io::LoadCameraInfoYaml(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
}

Pose Facing(double tilt_deg, double axis_deg, double spin_deg, const Eigen::Vector3d& p) {
  const double pi = std::numbers::pi;
  const Eigen::Vector3d axis(std::cos(axis_deg * kDeg), std::sin(axis_deg * kDeg), 0);
  Pose X = Pose::Identity();
  X.linear() = (Eigen::AngleAxisd(pi, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(spin_deg * kDeg, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(tilt_deg * kDeg, axis))
                   .toRotationMatrix();
  X.translation() = p;
  return X;
}

// The true pixel corners (TL, TR, BR, BL as printed) of a marker at X.
MarkerCorners Project(const CameraModel& cam, const Pose& X, double size) {
  const auto c = MarkerCornersInM(size);
  MarkerCorners out;
  for (std::size_t k = 0; k < 4; ++k) out[k] = *cam.Project(X * c[k]);
  return out;
}

double RotationError(const Pose& a, const Pose& b) {
  return RotationAngleBetween(Eigen::Quaterniond(a.linear()), Eigen::Quaterniond(b.linear()));
}

TEST(MarkerPose, ExactCornersGiveTheExactPoseThroughDistortion) {
  const CameraModel cam = Camera();
  for (const Pose& X : {Facing(0, 0, 10, {0.02, -0.01, 1.0}), Facing(50, 30, -70, {0.2, 0.1, 0.9}),
                        Facing(35, 200, 150, {-0.25, -0.15, 1.1})}) {
    const MarkerPoseResult r = EstimateMarkerPose(cam, Project(cam, X, 0.109), 0.109);
    ASSERT_TRUE(r.ok);
    EXPECT_LT((r.X_CM.translation() - X.translation()).norm(), 1e-7);
    EXPECT_LT(RotationError(r.X_CM, X), 1e-7);
    EXPECT_LT(r.solutions[0].reprojection_rms_px, 1e-6);
  }
}

TEST(MarkerPose, TheTwoSolutionsAndThePriorResolveTheAmbiguity) {
  // A small, nearly face-on marker with corner noise: the mirror solution fits
  // almost as well. The prior picks the right one.
  const CameraModel cam = Camera();
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.3);
  int ambiguous = 0, wrong_without_prior = 0, wrong_with_prior = 0;
  for (int k = 0; k < 100; ++k) {
    const Pose X = Facing(12, 360.0 * k / 100, 0, {0.0, 0.0, 1.5});
    MarkerCorners c = Project(cam, X, 0.109);
    for (auto& p : c) p += Eigen::Vector2d(noise(rng), noise(rng));
    const MarkerPoseResult free = EstimateMarkerPose(cam, c, 0.109);
    Pose prior = X;
    prior.linear() = X.linear() * Eigen::AngleAxisd(4 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
    MarkerPoseOptions o;
    o.corner_sigma_px = 0.3;  // the noise level of this case
    const MarkerPoseResult guided = EstimateMarkerPose(cam, c, 0.109, o, prior);
    ASSERT_TRUE(free.ok && guided.ok);
    ambiguous += free.ambiguous;
    wrong_without_prior += RotationError(free.X_CM, X) > 10 * kDeg;
    ASSERT_TRUE(free.ok && guided.ok);
    ambiguous += free.ambiguous;
    wrong_without_prior += RotationError(free.X_CM, X) > 10 * kDeg;
    wrong_with_prior += RotationError(guided.X_CM, X) > 10 * kDeg;
    if (RotationError(guided.X_CM, X) > 10 * kDeg) {
      std::printf("k=%d ratio %.2f by_prior %d err0 %.2f err1 %.2f rms %.3f %.3f\n", k, guided.error_ratio,
                  guided.chosen_by_prior, RotationError(guided.solutions[0].X_CM, X) / kDeg,
                  RotationError(guided.solutions[1].X_CM, X) / kDeg, guided.solutions[0].reprojection_rms_px,
                  guided.solutions[1].reprojection_rms_px);
    }
    // When flagged, both minima are reported, and they differ.
    if (free.ambiguous) {
      EXPECT_GT(RotationError(free.solutions[0].X_CM, free.solutions[1].X_CM), 1 * kDeg);
    }
  }
  std::printf(
      "12 deg tilt at 1.5 m (38 px), 0.3 px noise: ambiguous %d/100, flipped %d/100 without prior, %d/100 with it\n",
      ambiguous, wrong_without_prior, wrong_with_prior);
  EXPECT_GT(ambiguous, 20);           // the flag is raised where the flip happens
  EXPECT_GT(wrong_without_prior, 5);  // the case is really ambiguous
  EXPECT_EQ(wrong_with_prior, 0);
}

TEST(MarkerPose, CovarianceMatchesTheScatterUnderCornerNoise) {
  // NEES: with corner noise sigma known, delta^T P^-1 delta averages 6.
  const CameraModel cam = Camera();
  const Pose X = Facing(40, 70, 20, {0.05, 0.02, 1.0});
  const MarkerCorners exact = Project(cam, X, 0.109);
  std::mt19937 rng(4);
  const double sigma = 0.3;
  std::normal_distribution<double> noise(0.0, sigma);
  MarkerPoseOptions o;
  o.corner_sigma_px = sigma;
  double nees = 0.0;
  const int trials = 400;
  for (int t = 0; t < trials; ++t) {
    MarkerCorners c = exact;
    for (auto& p : c) p += Eigen::Vector2d(noise(rng), noise(rng));
    const MarkerPoseResult r = EstimateMarkerPose(cam, c, 0.109, o, X);
    ASSERT_TRUE(r.ok);
    Eigen::Matrix<double, 6, 1> d;
    d.head<3>() = QuaternionLog(Eigen::Quaterniond(r.X_CM.linear().transpose() * X.linear()));  // in M
    d.tail<3>() = X.translation() - r.X_CM.translation();
    nees += d.dot(r.covariance.ldlt().solve(d));
  }
  nees /= trials;
  std::printf("NEES over %d trials: %.2f (6 expected; below 6 because sigma^2 = max(noise, residual))\n", trials, nees);
  EXPECT_GT(nees, 3.0);
  EXPECT_LT(nees, 7.5);
}

TEST(MarkerPose, PrototypeLikeSequenceMeetsTheAccuracyTargets) {
  // 640x480, f = 530 px, the 0.109 m marker at 0.8-1.2 m, tilt up to 50 deg,
  // noise sigma 4, mild blur; detection, refinement and pose as in flight.
  const CameraModel cam = Camera();
  const MarkerSpec spec{"aruco:DICT_6X6_250", 0, 0.109, ""};
  synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), spec.size);
  const auto detector = MarkerDetector::Create(spec.family, cam);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> pos_err, rot_err;
  int frames = 0, detected = 0, flips = 0;
  for (int f = 0; f < 60; ++f) {
    const double d = 0.8 + 0.4 * u(rng);
    const Pose X = Facing(50 * u(rng), 360 * u(rng), 360 * u(rng), {0.12 * (u(rng) - 0.5), 0.08 * (u(rng) - 0.5), d});
    Pose X_end = X;
    X_end.translation().x() += 0.002;  // about 1 px of motion blur
    synth::RenderOptions o;
    o.noise_sigma = 4;
    o.seed = static_cast<std::uint64_t>(f + 1);
    o.blur_steps = 3;  // 1 px of motion needs few sub-exposures
    Pose X_mid = X;
    X_mid.translation().x() += 0.001;
    const cv::Mat img = renderer.Render(X, X_end, o);
    ++frames;
    const auto found = detector->Detect(img);
    if (found.size() != 1 || found[0].id != spec.id) continue;
    ++detected;
    Pose prior = X_mid;
    prior.linear() = X_mid.linear() * Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const MarkerPoseResult r = EstimateMarkerPose(cam, found[0].corners, spec.size, {}, prior);
    ASSERT_TRUE(r.ok);
    pos_err.push_back((r.X_CM.translation() - X_mid.translation()).norm());
    rot_err.push_back(RotationError(r.X_CM, X_mid));
    flips += rot_err.back() > 10 * kDeg;
  }
  ASSERT_FALSE(pos_err.empty());
  std::sort(pos_err.begin(), pos_err.end());
  std::sort(rot_err.begin(), rot_err.end());
  const double pos_median = pos_err[pos_err.size() / 2];
  const double rot_median = rot_err[rot_err.size() / 2] / kDeg;
  std::printf(
      "prototype-like: detected %d/%d, median position error %.2f mm, median rotation error %.3f deg, max %.3f deg\n",
      detected, frames, 1e3 * pos_median, rot_median, rot_err.back() / kDeg);
  EXPECT_GE(detected, 57);
  EXPECT_LE(pos_median, 0.005);
  EXPECT_LE(rot_median, 0.5);
  EXPECT_EQ(flips, 0);
}

TEST(MarkerPose, DegenerateInputIsReportedNotThrown) {
  const CameraModel cam = Camera();
  MarkerCorners line = {Eigen::Vector2d(100, 100), Eigen::Vector2d(110, 100), Eigen::Vector2d(120, 100),
                        Eigen::Vector2d(130, 100)};
  EXPECT_FALSE(EstimateMarkerPose(cam, line, 0.109).ok);
  MarkerCorners nan = line;
  nan[2].x() = std::nan("");
  EXPECT_FALSE(EstimateMarkerPose(cam, nan, 0.109).ok);
  EXPECT_FALSE(EstimateMarkerPose(cam, Project(cam, Facing(0, 0, 0, {0, 0, 1}), 0.1), -1.0).ok);
}

}  // namespace
}  // namespace fpr::vision
