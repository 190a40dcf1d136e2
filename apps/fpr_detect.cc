// fpr-detect: markers in images -> ids, refined corners, X_CM with both planar
// solutions, timing. Images come from files, a folder, a video, a V4L2 camera
// or a sequence dataset (whose ground truth, when present, gives each pose's
// error). One line per image (or JSON with --json); a bad image is reported on
// stderr and the others are still processed.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/core/utils/logger.hpp>
#include <optional>
#include <string>
#include <vector>

#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/common/pose.h"
#include "fpr/io/image_source.h"
#include "fpr/io/sequence.h"
#include "fpr/io/camera_io.h"
#include "fpr/vision/marker.h"
#include "fpr/vision/marker_detector.h"
#include "fpr/vision/marker_pose.h"

namespace {

nlohmann::json PoseJson(const fpr::Pose& X) {
  const fpr::PositionQuaternion pq = fpr::ToPositionQuaternion(X);
  return {{"p", {pq.p.x(), pq.p.y(), pq.p.z()}}, {"q", {pq.q.w(), pq.q.x(), pq.q.y(), pq.q.z()}}};
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Detect square markers in images and estimate X_CM, the marker's pose in the camera frame.\n"
      "Input: image files, or one of --sequence, --folder, --video, --device.",
      "fpr-detect"};
  std::string camera_file, family, dictionary_file, sequence_dir, folder, video, device;
  double size = 0.0;
  double rate_hz = 20.0;
  int only_id = -1;
  int device_frames = 100;
  int decimation = 2;
  bool json = false;
  bool track = false;
  std::vector<std::string> images;
  app.add_option("--camera", camera_file,
                 "camera intrinsics: ROS camera_info .yaml or ViSP .xml (default with --sequence: its camera.yaml)");
  app.add_option("--marker", family,
                 "marker family: tag36h11, tag25h9, tag16h5, tagCircle21h7, ..., aruco:ARUCO_MIP_36h12, "
                 "aruco:DICT_6X6_250, ... (default with --sequence: its meta.yaml)");
  app.add_option("--size", size, "side of the marker's black square, metres (default with --sequence: meta.yaml)")
      ->check(CLI::PositiveNumber);
  app.add_option("--dictionary", dictionary_file,
                 "ArUco dictionary in OpenCV's readDictionary YAML; --marker is then aruco:NAME with any NAME");
  app.add_option("--id", only_id, "report only this id (default: every id)");
  app.add_flag("--json", json, "print one JSON array with an object per image");
  app.add_option("--decimation", decimation,
                 "search first on the image shrunk by this factor, then at full resolution if nothing is found "
                 "(corners are always refined at full resolution); 1 for scenes of several small markers")
      ->check(CLI::Range(1, 8));
  app.add_flag("--track", track, "search around the previous detection first (region-of-interest tracking)");
  auto* seq_opt = app.add_option("--sequence", sequence_dir, "sequence dataset folder (meta.yaml, images.csv, ...)");
  auto* folder_opt = app.add_option("--folder", folder, "every image of a folder, in name order");
  auto* video_opt = app.add_option("--video", video, "a video file");
  auto* device_opt = app.add_option("--device", device, "a V4L2 camera, e.g. /dev/video0");
  app.add_option("--frames", device_frames, "frames to take from --device")->check(CLI::PositiveNumber);
  app.add_option("--rate", rate_hz, "frame rate that stamps image files and --folder, Hz")->check(CLI::PositiveNumber);
  auto* images_opt = app.add_option("images", images, "image files (any format OpenCV reads)");
  for (auto* a : {seq_opt, folder_opt, video_opt, device_opt, images_opt}) {
    for (auto* b : {seq_opt, folder_opt, video_opt, device_opt, images_opt}) {
      if (a != b) a->excludes(b);
    }
  }
  CLI11_PARSE(app, argc, argv);
  // Our own one-line errors replace OpenCV's warnings on unreadable files.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);

  fpr::vision::CameraModel camera;
  std::unique_ptr<fpr::vision::MarkerDetector> detector;
  std::optional<fpr::io::SequenceDataset> dataset;
  std::unique_ptr<fpr::io::ImageSource> source;
  try {
    if (!sequence_dir.empty()) {
      dataset = fpr::io::SequenceDataset::Open(sequence_dir);
      const fpr::vision::MarkerSpec& m = dataset->meta().marker;
      if (family.empty()) {
        family = m.family;
        if (dictionary_file.empty()) dictionary_file = m.dictionary_file;
      }
      if (size == 0.0) size = m.size;
      if (only_id < 0) only_id = m.id;
      camera = camera_file.empty() ? dataset->camera() : fpr::io::LoadCamera(camera_file);
      source = fpr::io::OpenSequenceSource(*dataset);
    } else {
      if (camera_file.empty() || family.empty() || size == 0.0) {
        throw fpr::ConfigError("--camera, --marker and --size are required (unless --sequence gives them)");
      }
      camera = fpr::io::LoadCamera(camera_file);
      if (!folder.empty()) {
        source = fpr::io::OpenFolderSource(folder, rate_hz);
      } else if (!video.empty()) {
        source = fpr::io::OpenVideoSource(video);
      } else if (!device.empty()) {
        source = fpr::io::OpenV4l2Source(device, camera.width, camera.height, rate_hz);
      } else if (!images.empty()) {
        source = fpr::io::OpenFileListSource(images, rate_hz);
      } else {
        throw fpr::ConfigError("no input: give image files, --sequence, --folder, --video or --device");
      }
    }
    fpr::vision::DetectorOptions options;
    options.dictionary_file = dictionary_file;
    options.decimation = decimation;
    detector = fpr::vision::MarkerDetector::Create(family, camera, options);
  } catch (const std::exception& e) {
    return fpr::apps::Fail("fpr-detect", e);
  }

  nlohmann::json all = nlohmann::json::array();
  int failures = 0, frames = 0, detected_frames = 0;
  std::vector<double> position_errors, rotation_errors;
  std::optional<fpr::vision::MarkerCorners> previous;
  std::optional<fpr::Pose> prior;
  fpr::io::StampedImage frame;
  for (int taken = 0; (device.empty() || taken < device_frames) && source->Next(frame); ++taken) {
    nlohmann::json entry = {{"file", frame.name}, {"t_ns", frame.t_ns}};
    std::string error = frame.error;
    if (error.empty() && (frame.gray.cols != camera.width || frame.gray.rows != camera.height)) {
      error = "image is " + std::to_string(frame.gray.cols) + "x" + std::to_string(frame.gray.rows) +
              " but the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height);
    }
    if (!error.empty()) {
      ++failures;
      std::fprintf(stderr, "fpr-detect: %s: %s\n", frame.name.c_str(), error.c_str());
      entry["error"] = error;
      all.push_back(entry);
      continue;
    }
    ++frames;
    // Timed: detection and pose, not the file reading.
    const auto t0 = std::chrono::steady_clock::now();
    const bool can_track = track && previous && only_id >= 0;
    const std::vector<fpr::vision::MarkerDetection> found =
        can_track ? detector->Track(frame.gray, *previous, only_id) : detector->Detect(frame.gray);
    std::vector<std::pair<const fpr::vision::MarkerDetection*, fpr::vision::MarkerPoseResult>> poses;
    for (const fpr::vision::MarkerDetection& d : found) {
      if (only_id >= 0 && d.id != only_id) continue;
      poses.emplace_back(&d,
                         fpr::vision::EstimateMarkerPose(camera, d.corners, size, {}, track ? prior : std::nullopt));
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const std::optional<fpr::Pose> truth = dataset ? dataset->CameraToMarkerAt(frame.t_ns) : std::nullopt;

    nlohmann::json detections = nlohmann::json::array();
    std::string line = frame.name + ":";
    previous.reset();
    for (const auto& [d, pose] : poses) {
      nlohmann::json det = {{"id", d->id}, {"refined", d->refined}};
      nlohmann::json corners = nlohmann::json::array();
      for (const auto& c : d->corners) corners.push_back({c.x(), c.y()});
      det["corners"] = corners;
      if (only_id >= 0) previous = d->corners;
      if (pose.ok) {
        det["X_CM"] = PoseJson(pose.X_CM);
        det["X_CM_other"] = PoseJson(pose.solutions[1].X_CM);
        det["reprojection_rms_px"] = {pose.solutions[0].reprojection_rms_px, pose.solutions[1].reprojection_rms_px};
        det["ambiguous"] = pose.ambiguous;
        det["poor_fit"] = pose.poor_fit;
        if (only_id >= 0) prior = pose.X_CM;
        const fpr::PositionQuaternion pq = fpr::ToPositionQuaternion(pose.X_CM);
        char buf[256];
        std::snprintf(buf, sizeof buf, " id %d p [%.4f %.4f %.4f] q [%.5f %.5f %.5f %.5f] rms %.3f/%.3f px%s", d->id,
                      pq.p.x(), pq.p.y(), pq.p.z(), pq.q.w(), pq.q.x(), pq.q.y(), pq.q.z(),
                      pose.solutions[0].reprojection_rms_px, pose.solutions[1].reprojection_rms_px,
                      pose.ambiguous ? " AMBIGUOUS" : (pose.poor_fit ? " POOR-FIT" : ""));
        line += buf;
        if (truth && (only_id < 0 || d->id == only_id)) {
          const double dp = (pose.X_CM.translation() - truth->translation()).norm();
          const double dr =
              fpr::RotationAngleBetween(Eigen::Quaterniond(pose.X_CM.linear()), Eigen::Quaterniond(truth->linear())) *
              180 / std::numbers::pi;
          det["error"] = {{"position_m", dp}, {"rotation_deg", dr}};
          position_errors.push_back(dp);
          rotation_errors.push_back(dr);
          std::snprintf(buf, sizeof buf, " err %.1f mm %.2f deg", 1e3 * dp, dr);
          line += buf;
        }
      } else {
        det["X_CM"] = nullptr;
        line += " id " + std::to_string(d->id) + " (no pose: degenerate corners)";
      }
      detections.push_back(det);
    }
    if (!detections.empty()) ++detected_frames;
    if (truth) entry["truth_X_CM"] = PoseJson(*truth);
    entry["detections"] = detections;
    entry["time_ms"] = ms;
    all.push_back(entry);
    if (!json) {
      if (detections.empty()) line += " no marker";
      std::printf("%s (%.2f ms)\n", line.c_str(), ms);
    }
  }
  if (json) {
    std::cout << all.dump(2) << "\n";
  } else if (frames > 1) {
    std::printf("%s: marker in %d of %d frames", source->Describe().c_str(), detected_frames, frames);
    if (!position_errors.empty()) {
      std::printf("; median error %.1f mm, %.2f deg; max rotation error %.2f deg", 1e3 * Median(position_errors),
                  Median(rotation_errors), *std::max_element(rotation_errors.begin(), rotation_errors.end()));
    }
    std::printf("\n");
  }
  return failures == 0 ? fpr::kExitOk : fpr::kExitPartial;  // some images could not be read
}
