// Real images from ViSP's AprilTag benchmark in Debian's visp-images-data
// (640x480, one image per family, five tags each). Its corner files list
// bottom-left, bottom-right, top-right, top-left as printed, in AprilTag's
// pixel convention (pixel centres at +0.5), converted here to ours
// (docs/frames.md). Measured: they equal ViSP's own detections to 0.000 px,
// so they are a reference for the backend and our conversion of it (order and
// half-pixel shift), not independent truth; our refined corners must agree
// with them to well under the 0.15 px corner target.
//
// The benchmark's cMo_<id>.txt poses are the independent truth. Its camera and
// tag sizes are not shipped with the images; ViSP's own test of this folder
// (modules/detection/test/testAprilTag.cpp, "Apriltag pose estimation test")
// states them: fx = fy = 700 px, principal point (320, 240) in its
// convention, no distortion; outer tag side 0.25 m for ids 0-2 and 0.125 m for
// ids 3-4, the black square being 8/10 (tag36h11), 7/9 (tag25h9) or 6/8
// (tag16h5) of it.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <tuple>

#include "fpr/common/config.h"
#include "fpr/vision/marker_detector.h"
#include "fpr/vision/marker_pose.h"

namespace fpr::vision {
namespace {

const std::string kDir = "/usr/share/visp-images-data/ViSP-images/AprilTag/benchmark/640x480/";

std::map<int, MarkerCorners> GroundTruth(const std::string& path) {
  std::ifstream in(path);
  std::map<int, MarkerCorners> out;
  int id;
  while (in >> id) {
    double u[4], v[4];
    for (int k = 0; k < 4; ++k) in >> u[k] >> v[k];
    const int order[4] = {3, 2, 1, 0};  // BL, BR, TR, TL -> TL, TR, BR, BL
    for (int k = 0; k < 4; ++k) out[id][static_cast<std::size_t>(k)] = {u[order[k]] - 0.5, v[order[k]] - 0.5};
  }
  return out;
}

CameraModel Pinhole() {
  // The benchmark's images are distortion-free; corner refinement only needs
  // the distortion (none), not the focal length.
  CameraModel cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = cam.fy = 600;
  cam.cx = 319.5;
  cam.cy = 239.5;
  return cam;
}

struct Result {
  int found = 0, expected = 0;
  double raw_rms = 0, rms = 0;
};

Result Measure(const std::string& family, const std::string& stem) {
  const cv::Mat img = cv::imread(kDir + stem + "_640x480.png", cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(img.empty()) << stem;
  const auto truth = GroundTruth(kDir + "corners_" + stem + ".txt");
  const auto detections = MarkerDetector::Create(family, Pinhole())->Detect(img);
  Result r;
  r.expected = static_cast<int>(truth.size());
  double raw_sq = 0, sq = 0;
  Eigen::Vector2d raw_mean = Eigen::Vector2d::Zero();
  int n = 0;
  for (const MarkerDetection& d : detections) {
    const auto it = truth.find(d.id);
    EXPECT_NE(it, truth.end()) << family << " reported id " << d.id << ", which is not in the image";
    if (it == truth.end()) continue;
    ++r.found;
    for (int k = 0; k < 4; ++k) {
      raw_sq += (d.raw_corners[k] - it->second[k]).squaredNorm();
      raw_mean += d.raw_corners[k] - it->second[k];
      sq += (d.corners[k] - it->second[k]).squaredNorm();
      ++n;
    }
  }
  r.raw_rms = std::sqrt(raw_sq / std::max(n, 1));
  r.rms = std::sqrt(sq / std::max(n, 1));
  raw_mean /= std::max(n, 1);
  std::printf("%-18s found %d/%d  backend RMS %.3f px (mean %+.3f, %+.3f)  ours RMS %.3f px\n", family.c_str(), r.found,
              r.expected, r.raw_rms, raw_mean.x(), raw_mean.y(), r.rms);
  return r;
}

TEST(RealImages, ViSPAprilTagBenchmarkCornersAgree) {
  if (!std::ifstream(kDir + "corners_tag36_11.txt")) GTEST_SKIP() << "visp-images-data is not installed";
  // Families whose black square is surrounded by white: corners refined.
  for (const auto& [family, stem] : std::vector<std::pair<std::string, std::string>>{
           {"tag36h11", "tag36_11"}, {"tag25h9", "tag25_09"}, {"tag16h5", "tag16_05"}}) {
    const Result r = Measure(family, stem);
    EXPECT_EQ(r.found, r.expected) << family;
    EXPECT_LT(r.rms, 0.15) << family;
  }
  // tagCircle21h7 has no square border to refine: its corners are the
  // backend's, in our convention.
  const Result circle = Measure("tagCircle21h7", "tag21_07");
  EXPECT_EQ(circle.found, circle.expected);
  EXPECT_LT(circle.rms, 0.15);
}

Pose LoadCmo(const std::string& path) {
  std::ifstream in(path);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) in >> m(r, c);
  }
  EXPECT_TRUE(in) << path;
  Pose X = Pose::Identity();
  X.matrix() = m;
  return X;
}

TEST(RealImages, PosesMatchTheBenchmarksPublishedGroundTruth) {
  if (!std::ifstream(kDir + "cMo_0.txt")) GTEST_SKIP() << "visp-images-data is not installed";
  CameraModel cam = Pinhole();
  cam.fx = cam.fy = 700;
  // (320, 240) with pixel centres at +0.5 is (319.5, 239.5) in ours.
  cam.cx = 319.5;
  cam.cy = 239.5;
  // The poses' object frame is our M (origin at the centre, x right, y up as
  // printed, z out of the face): R_OM came out as the identity to 0.1 degree
  // on every tag, so cMo is X_CM directly.
  for (const auto& [family, stem, black_fraction] : std::vector<std::tuple<std::string, std::string, double>>{
           {"tag36h11", "tag36_11", 8.0 / 10}, {"tag25h9", "tag25_09", 7.0 / 9}, {"tag16h5", "tag16_05", 6.0 / 8}}) {
    const cv::Mat img = cv::imread(kDir + stem + "_640x480.png", cv::IMREAD_GRAYSCALE);
    const auto detections = MarkerDetector::Create(family, cam)->Detect(img);
    EXPECT_EQ(detections.size(), 5u) << family;
    for (const MarkerDetection& d : detections) {
      ASSERT_GE(d.id, 0);
      ASSERT_LT(d.id, 5);
      const double size = (d.id < 3 ? 0.25 : 0.125) * black_fraction;
      const Pose X_CM_truth = LoadCmo(kDir + "cMo_" + std::to_string(d.id) + ".txt");
      const MarkerPoseResult pose = EstimateMarkerPose(cam, d.corners, size);
      ASSERT_TRUE(pose.ok) << family << " id " << d.id;
      const double distance = X_CM_truth.translation().norm();
      const double dp = (pose.X_CM.translation() - X_CM_truth.translation()).norm();
      const double dr =
          RotationAngleBetween(Eigen::Quaterniond(pose.X_CM.linear()), Eigen::Quaterniond(X_CM_truth.linear())) * 180 /
          std::numbers::pi;
      std::printf("%-9s id %d at %.2f m (%3.0f px): position error %5.1f mm (%.2f %% of range), rotation %.2f deg%s\n",
                  family.c_str(), d.id, distance, 700 * size / X_CM_truth.translation().z(), 1e3 * dp,
                  100 * dp / distance, dr, pose.ambiguous ? " (ambiguous)" : "");
      EXPECT_LT(dp / distance, 0.01) << family << " id " << d.id;
      EXPECT_LT(dr, 1.0) << family << " id " << d.id;
    }
  }
}

TEST(RealImages, FamiliesMissingFromThisViSPBuildAreRefusedAtCreation) {
  // Known limitation, by name: Debian's ViSP lacks the big families.
  for (const char* family : {"tagStandard41h12", "tagCustom48h12", "tagCircle49h12", "tagStandard52h13"}) {
    EXPECT_THROW(MarkerDetector::Create(family, Pinhole()), ConfigError) << family;
  }
}

}  // namespace
}  // namespace fpr::vision
