// Real images from ViSP's AprilTag benchmark in Debian's visp-images-data
// (640x480, one image per family, five tags each). Its corner files list
// bottom-left, bottom-right, top-right, top-left as printed, in AprilTag's
// pixel convention (pixel centres at +0.5), converted here to ours
// (docs/frames.md). Measured: they equal ViSP's own detections to 0.000 px,
// so they are a reference for the backend and our conversion of it (order and
// half-pixel shift), not independent truth; our refined corners must agree
// with them to well under the 0.15 px corner target. (The benchmark's cMo
// poses are the independent truth; using them needs its intrinsics and tag
// size, not shipped with the images.)
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "fpr/common/config.h"
#include "fpr/vision/marker_detector.h"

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

TEST(RealImages, FamiliesMissingFromThisViSPBuildAreRefusedAtCreation) {
  // Known limitation, by name: Debian's ViSP lacks the big families.
  for (const char* family : {"tagStandard41h12", "tagCustom48h12", "tagCircle49h12", "tagStandard52h13"}) {
    EXPECT_THROW(MarkerDetector::Create(family, Pinhole()), ConfigError) << family;
  }
}

}  // namespace
}  // namespace fpr::vision
