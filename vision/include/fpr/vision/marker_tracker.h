// One camera's marker front end as it runs on board, frame after frame: look
// for the marker where it was in the last frame (MarkerDetector::Track, the
// whole frame when it is not there), take its pose with the last pose as the
// prior (EstimateMarkerPose), and pass on only poses safe to fuse
// (MarkerPoseResult::Trusted). fpr-replay, the vision-in-the-loop simulator
// and the flight program share it, so that all three see the same detections.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>

#include "fpr/common/pose.h"
#include "fpr/vision/camera_model.h"
#include "fpr/vision/marker.h"
#include "fpr/vision/marker_detector.h"
#include "fpr/vision/marker_pose.h"

namespace fpr::vision {

struct MarkerTrackerCounters {
  long frames = 0;
  long found = 0;       // the marker's id was detected
  long trusted = 0;     // ... and its pose was safe to fuse
  long full_frame = 0;  // frames searched in full (no previous corners, or the marker not in them)
};

struct MarkerObservation {
  Pose X_CM = Pose::Identity();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();  // EstimateMarkerPose's
  MarkerCorners corners = ZeroCorners();
};

class MarkerTracker {
 public:
  // Throws ConfigError for an unknown family (MarkerDetector::Create).
  MarkerTracker(const CameraModel& camera, const MarkerSpec& marker, const DetectorOptions& detector = {},
                const MarkerPoseOptions& pose = {});

  // The marker in this frame (CV_8UC1), when found and trusted. `prior_X_CM`:
  // the pose expected in this frame (the onboard filter's gyro-propagated
  // prediction), which chooses between the planar ambiguity's solutions;
  // without it, the last trusted pose (stale after a gap or a fast turn).
  std::optional<MarkerObservation> Process(const cv::Mat& gray, const std::optional<Pose>& prior_X_CM = {});
  // Forget the last corners and pose (the next frame is searched in full).
  void Reset();

  const MarkerTrackerCounters& counters() const { return counters_; }
  const CameraModel& camera() const { return camera_; }

 private:
  CameraModel camera_;
  MarkerSpec marker_;
  MarkerPoseOptions pose_options_;
  std::unique_ptr<MarkerDetector> detector_;
  std::optional<MarkerCorners> previous_;
  std::optional<Pose> prior_;
  MarkerTrackerCounters counters_;
};

}  // namespace fpr::vision
