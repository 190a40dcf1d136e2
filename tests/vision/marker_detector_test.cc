// Detection and corner accuracy on frames from the synthetic camera, whose
// geometry is exact (tests/synth/marker_renderer_test.cc): each case has its own
// bounds on the refined corners against the true projection.
#include "fpr/vision/marker_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "../support/marker_scenes.h"
#include "fpr/common/config.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/marker_pose.h"

namespace fpr::vision {
namespace {

CameraModel Camera() { return test::ShippedCamera(); }
Pose RandomPose(std::mt19937& rng, double distance, double tilt_deg) {
  return test::RandomMarkerPose(rng, distance, tilt_deg);
}

struct CornerStats {
  int frames = 0;
  int detected = 0;
  int wrong_id = 0;
  int poor_fit = 0;  // detections of the right marker whose pose is flagged poor_fit
  double max_reprojection_px = 0;
  double raw_sq = 0, refined_sq = 0;
  Eigen::Vector2d refined_sum = Eigen::Vector2d::Zero();
  Eigen::Vector2d raw_sum = Eigen::Vector2d::Zero();
  int corners = 0;
  double RawRms() const { return std::sqrt(raw_sq / std::max(1, corners)); }
  double RefinedRms() const { return std::sqrt(refined_sq / std::max(1, corners)); }
  Eigen::Vector2d RefinedMean() const { return refined_sum / std::max(1, corners); }
};

struct Case {
  const char* name;
  double distance;
  double tilt_deg;
  synth::RenderOptions options;
  double blur_m = 0.0;  // marker motion during the exposure
};

CornerStats MeasureCase(const std::string& family, const Case& c, int frames, unsigned seed) {
  const CameraModel cam = Camera();
  MarkerSpec spec{family, 7, 0.109, ""};
  synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), spec.size);
  const auto detector = MarkerDetector::Create(family, cam);
  std::mt19937 rng(seed);
  CornerStats s;
  for (int f = 0; f < frames; ++f) {
    const Pose X = RandomPose(rng, c.distance, c.tilt_deg);
    synth::RenderOptions o = c.options;
    o.seed = seed * 1000 + static_cast<unsigned>(f);
    cv::Mat img;
    if (c.blur_m > 0) {
      Pose X_end = X;
      X_end.translation().x() += c.blur_m;
      img = renderer.Render(X, X_end, o);
    } else {
      img = renderer.Render(X, o);
    }
    // Truth: the mid-exposure pose's corners.
    Pose X_mid = X;
    X_mid.translation().x() += 0.5 * c.blur_m;
    const auto truth = renderer.ProjectCorners(X_mid);
    ++s.frames;
    const auto found = detector->Detect(img);
    // FPR_DUMP_MISSES=DIR writes the frames where nothing was found, for a look.
    if (const char* dir = std::getenv("FPR_DUMP_MISSES"); found.empty() && dir) {
      cv::imwrite(std::string(dir) + "/miss_" + std::to_string(seed) + "_" + std::to_string(f) + ".png", img);
    }
    for (const MarkerDetection& d : found) {
      if (d.id != spec.id) {
        ++s.wrong_id;
        continue;
      }
      ++s.detected;
      const MarkerPoseResult pose = EstimateMarkerPose(cam, d.corners, spec.size);
      s.poor_fit += pose.poor_fit ? 1 : 0;
      s.max_reprojection_px = std::max(s.max_reprojection_px, pose.solutions[0].reprojection_rms_px);
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d raw = d.raw_corners[k] - (*truth)[k];
        const Eigen::Vector2d ref = d.corners[k] - (*truth)[k];
        s.raw_sq += raw.squaredNorm();
        s.refined_sq += ref.squaredNorm();
        s.refined_sum += ref;
        s.raw_sum += raw;
        ++s.corners;
      }
    }
  }
  const Eigen::Vector2d raw_mean = s.raw_sum / std::max(1, s.corners);
  std::printf(
      "%-20s %-18s detected %2d/%2d  raw RMS %.3f mean (%+.3f, %+.3f)  refined RMS %.3f mean (%+.3f, %+.3f) px"
      "  pose fit <= %.3f px\n",
      family.c_str(), c.name, s.detected, s.frames, s.RawRms(), raw_mean.x(), raw_mean.y(), s.RefinedRms(),
      s.RefinedMean().x(), s.RefinedMean().y(), s.max_reprojection_px);
  return s;
}

synth::RenderOptions Plain() { return {}; }
synth::RenderOptions Noisy(double sigma) {
  synth::RenderOptions o;
  o.noise_sigma = sigma;
  return o;
}
synth::RenderOptions LowContrast() {
  synth::RenderOptions o;
  o.black_level = 90;
  o.white_level = 140;
  o.noise_sigma = 2;
  return o;
}

void CheckEveryCase(const std::string& family) {
  // name, distance, tilt, options, blur; bounds below.
  // Every case must meet the corner target: RMS <= 0.15 px against the
  // true projection, mean offset <= 0.02 px.
  const CornerStats fronto = MeasureCase(family, {"fronto-parallel", 1.0, 0, Plain()}, 20, 1);
  const CornerStats oblique = MeasureCase(family, {"60 deg oblique", 0.8, 60, Plain()}, 20, 2);
  const CornerStats noisy = MeasureCase(family, {"noise sigma 8", 1.0, 30, Noisy(8)}, 20, 3);
  const CornerStats low = MeasureCase(family, {"low contrast", 1.0, 30, LowContrast()}, 20, 4);
  const CornerStats small = MeasureCase(family, {"small (~30 px)", 1.9, 20, Plain()}, 20, 5);
  const CornerStats blur = MeasureCase(family, {"motion blur 2.5 px", 1.0, 20, Plain(), 0.005}, 20, 6);
  for (const CornerStats* s : {&fronto, &oblique, &noisy, &low, &small, &blur}) {
    EXPECT_GE(s->detected, 19);
    EXPECT_LE(s->RefinedRms(), 0.15);
    EXPECT_LE(s->RefinedMean().norm(), 0.02);
    EXPECT_EQ(s->poor_fit, 0);  // good corners are never flagged
  }
  for (const CornerStats* s : {&fronto, &oblique, &noisy, &low, &small, &blur}) EXPECT_EQ(s->wrong_id, 0);
}

TEST(ArucoDetector, CornersOnRenderedFramesMeetTheirBounds) { CheckEveryCase("aruco:DICT_6X6_250"); }
TEST(AprilTagDetector, CornersOnRenderedFramesMeetTheirBounds) { CheckEveryCase("tag36h11"); }

TEST(ArucoDetector, RegionOfInterestFindsTheMarkerAndKeepsFullImageCoordinates) {
  const CameraModel cam = Camera();
  MarkerSpec spec{"aruco:DICT_6X6_250", 11, 0.109, ""};
  synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), spec.size);
  std::mt19937 rng(9);
  const Pose X = RandomPose(rng, 1.0, 20);
  const cv::Mat img = renderer.Render(X);
  const auto truth = *renderer.ProjectCorners(X);
  const auto detector = MarkerDetector::Create(spec.family, cam);
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (const auto& c : truth) {
    u0 = std::min(u0, c.x());
    v0 = std::min(v0, c.y());
    u1 = std::max(u1, c.x());
    v1 = std::max(v1, c.y());
  }
  const cv::Rect roi(static_cast<int>(u0) - 25, static_cast<int>(v0) - 25, static_cast<int>(u1 - u0) + 50,
                     static_cast<int>(v1 - v0) + 50);
  const auto found = detector->Detect(img, roi);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_LT((found[0].corners[0] - truth[0]).norm(), 0.3);
  // A region away from the marker finds nothing.
  EXPECT_TRUE(detector->Detect(img, cv::Rect(0, 0, 50, 50)).empty());
}

TEST(MarkerDetector, TrackingSearchesThePredictionFirstThenTheFullFrame) {
  const CameraModel cam = Camera();
  for (const char* family : {"tag36h11", "aruco:DICT_6X6_250"}) {
    MarkerSpec spec{family, 4, 0.109, ""};
    synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), spec.size);
    std::mt19937 rng(21);
    const Pose X = RandomPose(rng, 1.0, 25);
    const cv::Mat img = renderer.Render(X);
    const auto truth = *renderer.ProjectCorners(X);
    const auto detector = MarkerDetector::Create(family, cam);
    // A prediction a few pixels off: found in the region.
    MarkerCorners predicted = truth;
    for (auto& c : predicted) c += Eigen::Vector2d(6, -4);
    bool full = true;
    auto found = detector->Track(img, predicted, spec.id, &full);
    ASSERT_EQ(found.size(), 1u) << family;
    EXPECT_FALSE(full);
    EXPECT_LT((found[0].corners[2] - truth[2]).norm(), 0.3);
    // A prediction far away: falls back to the full frame and still finds it.
    for (auto& c : predicted) c += Eigen::Vector2d(-250, 180);
    found = detector->Track(img, predicted, spec.id, &full);
    ASSERT_EQ(found.size(), 1u) << family;
    EXPECT_TRUE(full);
  }
}

TEST(ArucoDetector, AprilTagDictionariesReadOfficialTagImagesInMarkerOrder) {
  // OpenCV < 5 lists corners of its DICT_APRILTAG_* markers rotated by 180
  // degrees relative to the official tag images (checked against them); we draw the official
  // images and rotate OpenCV's list back. Corners must land on the truth.
  const CameraModel cam = Camera();
  for (const char* family : {"aruco:DICT_APRILTAG_16h5", "aruco:DICT_APRILTAG_25h9", "aruco:DICT_APRILTAG_36h10",
                             "aruco:DICT_APRILTAG_36h11"}) {
    const MarkerSpec spec{family, 3, 0.109, ""};
    synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), spec.size);
    std::mt19937 rng(31);
    const Pose X = RandomPose(rng, 0.9, 30);
    const auto truth = *renderer.ProjectCorners(X);
    const auto found = MarkerDetector::Create(family, cam)->Detect(renderer.Render(X));
    ASSERT_EQ(found.size(), 1u) << family;
    EXPECT_EQ(found[0].id, spec.id) << family;
    for (int k = 0; k < 4; ++k) EXPECT_LT((found[0].corners[k] - truth[k]).norm(), 0.15) << family << " corner " << k;
  }
}

TEST(ArucoDetector, BadInputIsRejected) {
  const auto detector = MarkerDetector::Create("aruco:DICT_6X6_250", Camera());
  EXPECT_THROW(detector->Detect(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(detector->Detect(cv::Mat(10, 10, CV_32FC1)), std::invalid_argument);
  EXPECT_TRUE(detector->Detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))).empty());
  EXPECT_THROW(MarkerDetector::Create("aruco:DICT_NOPE", Camera()), ConfigError);
}

TEST(MarkerDetector, TheDecimatedSearchFindsMarkersFromAboutThirtyPixels) {
  // The smallest side of the black square, in pixels, down to which the 2x
  // decimated first search (not the full-resolution fallback) finds the
  // marker in all of 10 views at every size; and the full pipeline below it.
  const CameraModel cam = Camera();
  for (const char* family : {"aruco:ARUCO_MIP_36h12", "tag36h11"}) {
    const MarkerSpec spec{family, 1, 0.109, ""};
    synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), spec.size);
    const auto detector = MarkerDetector::Create(family, cam);
    int smallest = 0, smallest_found = 0;
    bool first_pass_complete = true, complete = true;
    for (int px = 40; px >= 12; px -= 2) {
      std::mt19937 rng(static_cast<unsigned>(px));
      int first_pass = 0, found = 0;
      for (int f = 0; f < 10; ++f) {
        const Pose X = RandomPose(rng, spec.size * cam.fx / px, 20);
        synth::RenderOptions o;
        o.noise_sigma = 3;
        o.seed = static_cast<unsigned>(f);
        for (const auto& d : detector->Detect(renderer.Render(X, o))) {
          if (d.id != spec.id) continue;
          ++found;
          first_pass += d.search_scale == 2;
        }
      }
      std::printf("%-22s %2d px: found %2d/10, by the decimated search %2d/10\n", family, px, found, first_pass);
      first_pass_complete = first_pass_complete && first_pass == 10;
      complete = complete && found == 10;
      if (first_pass_complete) smallest = px;
      if (complete) smallest_found = px;
    }
    // docs/vision.md: 26 px (ARUCO_MIP_36h12) and 30 px (tag36h11) measured;
    // the prototype's marker is 45-68 px.
    EXPECT_GT(smallest, 0) << family;
    EXPECT_LE(smallest, 32) << family;
    EXPECT_LE(smallest_found, 16) << family;  // the fallback finds the small ones
  }
}

}  // namespace
}  // namespace fpr::vision
