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

#include "cli.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/common/pose.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/image_source.h"
#include "fpr/io/sequence.h"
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

struct DetectArgs {
  std::string camera_file, family, dictionary_file, sequence_dir, folder, video, device;
  double size = 0.0;
  double rate_hz = 20.0;
  int only_id = -1;
  int device_frames = 100;
  int decimation = 2;
  bool json = false;
  bool track = false;
  std::vector<std::string> images;
};

void AddOptions(CLI::App& app, DetectArgs& a) {
  app.add_option("--camera", a.camera_file,
                 "camera intrinsics: ROS camera_info .yaml or ViSP .xml (default with --sequence: its camera.yaml)");
  app.add_option("--marker", a.family,
                 "marker family: tag36h11, tag25h9, tag16h5, tagCircle21h7, ..., aruco:ARUCO_MIP_36h12, "
                 "aruco:DICT_6X6_250, ... (default with --sequence: its meta.yaml)");
  app.add_option("--size", a.size, "side of the marker's black square, metres (default with --sequence: meta.yaml)")
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  app.add_option("--dictionary", a.dictionary_file,
                 "ArUco dictionary in OpenCV's readDictionary YAML; --marker is then aruco:NAME with any NAME");
  app.add_option("--id", a.only_id, "report only this id (default: every id)")
      ->check(fpr::apps::Number(fpr::Range::NonNegative()));
  app.add_flag("--json", a.json, "print one JSON array with an object per image");
  app.add_option("--decimation", a.decimation,
                 "search first on the image shrunk by this factor, then at full resolution if nothing is found "
                 "(corners are always refined at full resolution); 1 for scenes of several small markers")
      ->check(fpr::apps::Number(fpr::Range::Closed(1, 8)));
  app.add_flag("--track", a.track, "search around the previous detection first (region-of-interest tracking)");
  auto* seq_opt = app.add_option("--sequence", a.sequence_dir, "sequence dataset folder (meta.yaml, images.csv, ...)");
  auto* folder_opt = app.add_option("--folder", a.folder, "every image of a folder, in name order");
  auto* video_opt = app.add_option("--video", a.video, "a video file");
  auto* device_opt = app.add_option("--device", a.device, "a V4L2 camera, e.g. /dev/video0");
  app.add_option("--frames", a.device_frames, "frames to take from --device")
      ->check(fpr::apps::Number(fpr::Range::Positive()));
  app.add_option("--rate", a.rate_hz, "frame rate that stamps image files and --folder, Hz (0.01 to 10000)")
      ->check(fpr::apps::Number(fpr::Range::Closed(0.01, 10000)));
  auto* images_opt = app.add_option("images", a.images, "image files (any format OpenCV reads)");
  for (auto* x : {seq_opt, folder_opt, video_opt, device_opt, images_opt}) {
    for (auto* y : {seq_opt, folder_opt, video_opt, device_opt, images_opt}) {
      if (x != y) x->excludes(y);
    }
  }
}

// The camera, the detector and the images, from the options (a sequence
// fills in what they leave out). Throws ConfigError.
struct Input {
  fpr::vision::CameraModel camera;
  std::unique_ptr<fpr::vision::MarkerDetector> detector;
  std::optional<fpr::io::SequenceDataset> dataset;
  std::unique_ptr<fpr::io::ImageSource> source;
};

Input OpenInput(DetectArgs& a) {
  Input in;
  if (!a.sequence_dir.empty()) {
    in.dataset = fpr::io::SequenceDataset::Open(a.sequence_dir);
    const fpr::vision::MarkerSpec& m = in.dataset->meta().marker;
    if (a.family.empty()) {
      a.family = m.family;
      if (a.dictionary_file.empty()) a.dictionary_file = m.dictionary_file;
    }
    if (a.size == 0.0) a.size = m.size;
    if (a.only_id < 0) a.only_id = m.id;
    in.camera = a.camera_file.empty() ? in.dataset->camera() : fpr::io::LoadCamera(a.camera_file);
    in.source = fpr::io::OpenSequenceSource(*in.dataset);
  } else {
    if (a.camera_file.empty() || a.family.empty() || a.size == 0.0) {
      throw fpr::ConfigError("--camera, --marker and --size are required (unless --sequence gives them)");
    }
    in.camera = fpr::io::LoadCamera(a.camera_file);
    if (!a.folder.empty()) {
      in.source = fpr::io::OpenFolderSource(a.folder, a.rate_hz);
    } else if (!a.video.empty()) {
      in.source = fpr::io::OpenVideoSource(a.video);
    } else if (!a.device.empty()) {
      in.source = fpr::io::OpenV4l2Source(a.device, in.camera.width, in.camera.height, a.rate_hz);
    } else if (!a.images.empty()) {
      in.source = fpr::io::OpenFileListSource(a.images, a.rate_hz);
    } else {
      throw fpr::ConfigError("no input: give image files, --sequence, --folder, --video or --device");
    }
  }
  fpr::vision::DetectorOptions options;
  options.dictionary_file = a.dictionary_file;
  options.decimation = a.decimation;
  in.detector = fpr::vision::MarkerDetector::Create(a.family, in.camera, options);
  return in;
}

// Frame after frame: what was found, its poses, their errors against the
// sequence's truth; the region and prior of the last detection when tracking.
class Detection {
 public:
  Detection(const DetectArgs& a, const Input& in) : a_(a), in_(in) {}

  // The frame's JSON entry; `line` gets its one-line report.
  nlohmann::json Frame(const fpr::io::StampedImage& frame, std::string& line) {
    nlohmann::json entry = {{"file", frame.name}, {"t_ns", frame.t_ns}};
    ++frames_;
    // Timed: detection and pose, not the file reading.
    const auto t0 = std::chrono::steady_clock::now();
    const bool can_track = a_.track && previous_ && a_.only_id >= 0;
    const std::vector<fpr::vision::MarkerDetection> found =
        can_track ? in_.detector->Track(frame.gray, *previous_, a_.only_id) : in_.detector->Detect(frame.gray);
    std::vector<std::pair<const fpr::vision::MarkerDetection*, fpr::vision::MarkerPoseResult>> poses;
    for (const fpr::vision::MarkerDetection& d : found) {
      if (a_.only_id >= 0 && d.id != a_.only_id) continue;
      poses.emplace_back(
          &d, fpr::vision::EstimateMarkerPose(in_.camera, d.corners, a_.size, {}, a_.track ? prior_ : std::nullopt));
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const std::optional<fpr::Pose> truth = in_.dataset ? in_.dataset->CameraToMarkerAt(frame.t_ns) : std::nullopt;

    nlohmann::json detections = nlohmann::json::array();
    line = frame.name + ":";
    previous_.reset();
    for (const auto& [d, pose] : poses) detections.push_back(Detected(*d, pose, truth, line));
    if (!detections.empty()) ++detected_frames_;
    if (truth) entry["truth_X_CM"] = PoseJson(*truth);
    entry["detections"] = detections;
    entry["time_ms"] = ms;
    if (detections.empty()) line += " no marker";
    char buf[32];
    std::snprintf(buf, sizeof buf, " (%.2f ms)", ms);
    line += buf;
    return entry;
  }

  // "marker in N of M frames", with the median errors when there is a truth.
  std::string Summary(const std::string& source) const {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s: marker in %d of %d frames", source.c_str(), detected_frames_, frames_);
    std::string s = buf;
    if (!position_errors_.empty()) {
      std::snprintf(buf, sizeof buf, "; median error %.1f mm, %.2f deg; max rotation error %.2f deg",
                    1e3 * Median(position_errors_), Median(rotation_errors_),
                    *std::max_element(rotation_errors_.begin(), rotation_errors_.end()));
      s += buf;
    }
    return s;
  }
  int frames() const { return frames_; }

 private:
  nlohmann::json Detected(const fpr::vision::MarkerDetection& d, const fpr::vision::MarkerPoseResult& pose,
                          const std::optional<fpr::Pose>& truth, std::string& line) {
    nlohmann::json det = {{"id", d.id}, {"refined", d.refined}};
    nlohmann::json corners = nlohmann::json::array();
    for (const auto& c : d.corners) corners.push_back({c.x(), c.y()});
    det["corners"] = corners;
    if (a_.only_id >= 0) previous_ = d.corners;
    if (!pose.ok) {
      det["X_CM"] = nullptr;
      line += " id " + std::to_string(d.id) + " (no pose: degenerate corners)";
      return det;
    }
    det["X_CM"] = PoseJson(pose.X_CM);
    det["X_CM_other"] = PoseJson(pose.solutions[1].X_CM);
    det["reprojection_rms_px"] = {pose.solutions[0].reprojection_rms_px, pose.solutions[1].reprojection_rms_px};
    det["ambiguous"] = pose.ambiguous;
    det["poor_fit"] = pose.poor_fit;
    if (a_.only_id >= 0) prior_ = pose.X_CM;
    const fpr::PositionQuaternion pq = fpr::ToPositionQuaternion(pose.X_CM);
    char buf[256];
    std::snprintf(buf, sizeof buf, " id %d p [%.4f %.4f %.4f] q [%.5f %.5f %.5f %.5f] rms %.3f/%.3f px%s", d.id,
                  pq.p.x(), pq.p.y(), pq.p.z(), pq.q.w(), pq.q.x(), pq.q.y(), pq.q.z(),
                  pose.solutions[0].reprojection_rms_px, pose.solutions[1].reprojection_rms_px,
                  pose.ambiguous ? " AMBIGUOUS" : (pose.poor_fit ? " POOR-FIT" : ""));
    line += buf;
    if (truth && (a_.only_id < 0 || d.id == a_.only_id)) {
      const double dp = (pose.X_CM.translation() - truth->translation()).norm();
      const double dr =
          fpr::RotationAngleBetween(Eigen::Quaterniond(pose.X_CM.linear()), Eigen::Quaterniond(truth->linear())) * 180 /
          std::numbers::pi;
      det["error"] = {{"position_m", dp}, {"rotation_deg", dr}};
      position_errors_.push_back(dp);
      rotation_errors_.push_back(dr);
      std::snprintf(buf, sizeof buf, " err %.1f mm %.2f deg", 1e3 * dp, dr);
      line += buf;
    }
    return det;
  }

  const DetectArgs& a_;
  const Input& in_;
  int frames_ = 0, detected_frames_ = 0;
  std::vector<double> position_errors_, rotation_errors_;
  std::optional<fpr::vision::MarkerCorners> previous_;
  std::optional<fpr::Pose> prior_;
};

// Why a frame cannot be used, or empty.
std::string FrameProblem(const fpr::io::StampedImage& frame, const fpr::vision::CameraModel& camera) {
  if (!frame.error.empty()) return frame.error;
  if (frame.gray.cols != camera.width || frame.gray.rows != camera.height) {
    return "image is " + std::to_string(frame.gray.cols) + "x" + std::to_string(frame.gray.rows) +
           " but the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height);
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Detect square markers in images and estimate X_CM, the marker's pose in the camera frame.\n"
      "Input: image files, or one of --sequence, --folder, --video, --device.",
      "fpr-detect"};
  DetectArgs a;
  AddOptions(app, a);
  FPR_PARSE(app, argc, argv);
  // Our own one-line errors replace OpenCV's warnings on unreadable files.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);

  Input in;
  try {
    in = OpenInput(a);
  } catch (const std::exception& e) {
    return fpr::apps::Fail("fpr-detect", e);
  }

  nlohmann::json all = nlohmann::json::array();
  int failures = 0;
  Detection detection(a, in);
  fpr::io::StampedImage frame;
  // Whatever stops the loop (a source that fails, a decoder's exception),
  // the images already done are kept: their lines are out, their JSON is
  // printed below, and the error ends the run with its own line.
  std::optional<int> stopped;
  try {
    for (int taken = 0; (a.device.empty() || taken < a.device_frames) && in.source->Next(frame); ++taken) {
      if (const std::string error = FrameProblem(frame, in.camera); !error.empty()) {
        ++failures;
        std::fprintf(stderr, "fpr-detect: %s: %s\n", frame.name.c_str(), error.c_str());
        all.push_back({{"file", frame.name}, {"t_ns", frame.t_ns}, {"error", error}});
        continue;
      }
      std::string line;
      all.push_back(detection.Frame(frame, line));
      if (!a.json) std::printf("%s\n", line.c_str());
    }
  } catch (const std::exception& e) {
    all.push_back({{"file", in.source->Describe()}, {"error", e.what()}});
    stopped = fpr::apps::Fail("fpr-detect", e);
  }
  if (stopped) {
    if (a.json) std::cout << all.dump(2) << "\n";
    return *stopped;
  }
  if (a.json) {
    std::cout << all.dump(2) << "\n";
  } else if (detection.frames() > 1) {
    std::printf("%s\n", detection.Summary(in.source->Describe()).c_str());
  }
  // No image at all is no success: an empty sequence or folder, a video
  // that holds no frame.
  if (all.empty()) {
    std::fprintf(stderr, "fpr-detect: %s: no image in it: nothing detected\n", in.source->Describe().c_str());
    return fpr::kExitBadInput;
  }
  return failures == 0 ? fpr::kExitOk : fpr::kExitPartial;  // some images could not be read
}
