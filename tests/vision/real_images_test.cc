// Real images with published ground truth: ViSP's AprilTag benchmark in Debian's
// visp-images-data (640x480, one image per family, five tags each, with the
// corners of every tag). The ground-truth corners are listed bottom-left,
// bottom-right, top-right, top-left as printed, in AprilTag's pixel convention
// (pixel centres at +0.5); they are converted to ours (docs/frames.md).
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

TEST(RealImages, ViSPAprilTagBenchmarkCorners) {
  if (!std::ifstream(kDir + "corners_tag36_11.txt")) GTEST_SKIP() << "visp-images-data is not installed";
  // Families whose black square is surrounded by white: corners refined.
  for (const auto& [family, stem] : std::vector<std::pair<std::string, std::string>>{
           {"tag36h11", "tag36_11"}, {"tag25h9", "tag25_09"}, {"tag16h5", "tag16_05"}}) {
    const Result r = Measure(family, stem);
    EXPECT_EQ(r.found, r.expected) << family;
    EXPECT_LT(r.rms, 0.15) << family;
  }
  // Known limitation, by name: tagCircle21h7 has no square border to refine,
  // so its corners are the backend's (0.71 px here); detection must still work.
  const Result circle = Measure("tagCircle21h7", "tag21_07");
  EXPECT_EQ(circle.found, circle.expected);
}

TEST(RealImages, FamiliesMissingFromThisViSPBuildAreRefusedAtCreation) {
  // Known limitation, by name: Debian's ViSP lacks the big families.
  for (const char* family : {"tagStandard41h12", "tagCustom48h12", "tagCircle49h12", "tagStandard52h13"}) {
    EXPECT_THROW(MarkerDetector::Create(family, Pinhole()), ConfigError) << family;
  }
}

}  // namespace
}  // namespace fpr::vision
