// fpr-detect: markers in images -> ids, refined corners, X_CM with both planar
// solutions, timing. One line per image (or JSON with --json); a bad image is
// reported on stderr and the others are still processed.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "fpr/common/config.h"
#include "fpr/common/pose.h"
#include "fpr/vision/camera_io.h"
#include "fpr/vision/marker.h"
#include "fpr/vision/marker_detector.h"
#include "fpr/vision/marker_pose.h"

namespace {

nlohmann::json PoseJson(const fpr::Pose& X) {
  const fpr::PositionQuaternion pq = fpr::ToPositionQuaternion(X);
  return {{"p", {pq.p.x(), pq.p.y(), pq.p.z()}}, {"q", {pq.q.w(), pq.q.x(), pq.q.y(), pq.q.z()}}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Detect square markers in images and estimate X_CM, the marker's pose in the camera frame.",
               "fpr-detect"};
  std::string camera_file;
  std::string family;
  double size = 0.0;
  int only_id = -1;
  bool json = false;
  std::vector<std::string> images;
  app.add_option("--camera", camera_file, "camera intrinsics: ROS camera_info .yaml or ViSP .xml")->required();
  app.add_option("--marker", family,
                 "marker family: tag36h11, tag25h9, tag16h5, tagStandard41h12, ... or aruco:DICT_6X6_250, ...")
      ->required();
  app.add_option("--size", size, "side of the marker's black square, metres")->required()->check(CLI::PositiveNumber);
  app.add_option("--id", only_id, "report only this id (default: every id)");
  app.add_flag("--json", json, "print one JSON array with an object per image");
  app.add_option("images", images, "image files (any format OpenCV reads)")->required();
  CLI11_PARSE(app, argc, argv);
  // Our own one-line errors replace OpenCV's warnings on unreadable files.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);

  fpr::vision::CameraModel camera;
  std::unique_ptr<fpr::vision::MarkerDetector> detector;
  try {
    camera = fpr::vision::LoadCamera(camera_file);
    detector = fpr::vision::MarkerDetector::Create(family, camera);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fpr-detect: %s\n", e.what());
    return 2;
  }

  nlohmann::json all = nlohmann::json::array();
  int failures = 0;
  for (const std::string& file : images) {
    nlohmann::json entry = {{"file", file}};
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat gray = cv::imread(file, cv::IMREAD_GRAYSCALE);
    std::string error;
    if (gray.empty()) {
      error = "cannot read the image (missing, empty or not an image)";
    } else if (gray.cols != camera.width || gray.rows != camera.height) {
      error = "image is " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + " but the camera file " +
              camera_file + " is for " + std::to_string(camera.width) + "x" + std::to_string(camera.height);
    }
    if (!error.empty()) {
      ++failures;
      std::fprintf(stderr, "fpr-detect: %s: %s\n", file.c_str(), error.c_str());
      entry["error"] = error;
      all.push_back(entry);
      continue;
    }
    nlohmann::json detections = nlohmann::json::array();
    std::string line = file + ":";
    for (const fpr::vision::MarkerDetection& d : detector->Detect(gray)) {
      if (only_id >= 0 && d.id != only_id) continue;
      const fpr::vision::MarkerPoseResult pose = fpr::vision::EstimateMarkerPose(camera, d.corners, size);
      nlohmann::json det = {{"id", d.id}, {"refined", d.refined}};
      nlohmann::json corners = nlohmann::json::array();
      for (const auto& c : d.corners) corners.push_back({c.x(), c.y()});
      det["corners"] = corners;
      if (pose.ok) {
        det["X_CM"] = PoseJson(pose.X_CM);
        det["X_CM_other"] = PoseJson(pose.solutions[1].X_CM);
        det["reprojection_rms_px"] = {pose.solutions[0].reprojection_rms_px, pose.solutions[1].reprojection_rms_px};
        det["ambiguous"] = pose.ambiguous;
        const fpr::PositionQuaternion pq = fpr::ToPositionQuaternion(pose.X_CM);
        char buf[256];
        std::snprintf(buf, sizeof buf, " id %d p [%.4f %.4f %.4f] q [%.5f %.5f %.5f %.5f] rms %.3f/%.3f px%s", d.id,
                      pq.p.x(), pq.p.y(), pq.p.z(), pq.q.w(), pq.q.x(), pq.q.y(), pq.q.z(),
                      pose.solutions[0].reprojection_rms_px, pose.solutions[1].reprojection_rms_px,
                      pose.ambiguous ? " AMBIGUOUS" : "");
        line += buf;
      } else {
        det["X_CM"] = nullptr;
        line += " id " + std::to_string(d.id) + " (no pose: degenerate corners)";
      }
      detections.push_back(det);
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    entry["detections"] = detections;
    entry["time_ms"] = ms;
    all.push_back(entry);
    if (!json) {
      if (detections.empty()) line += " no marker";
      std::printf("%s (%.2f ms)\n", line.c_str(), ms);
    }
  }
  if (json) std::cout << all.dump(2) << "\n";
  return failures == 0 ? 0 : 1;
}
