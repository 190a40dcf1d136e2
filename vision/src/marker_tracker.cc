#include "fpr/vision/marker_tracker.h"

namespace fpr::vision {

namespace {
DetectorOptions WithDictionary(DetectorOptions o, const MarkerSpec& marker) {
  if (o.dictionary_file.empty()) o.dictionary_file = marker.dictionary_file;
  return o;
}
}  // namespace

MarkerTracker::MarkerTracker(const CameraModel& camera, const MarkerSpec& marker, const DetectorOptions& detector,
                             const MarkerPoseOptions& pose)
    : camera_(camera),
      marker_(marker),
      pose_options_(pose),
      detector_(MarkerDetector::Create(marker.family, camera, WithDictionary(detector, marker))) {}

void MarkerTracker::Reset() {
  previous_.reset();
  prior_.reset();
}

std::optional<MarkerObservation> MarkerTracker::Process(const cv::Mat& gray, const std::optional<Pose>& prior_X_CM) {
  ++counters_.frames;
  bool full = true;
  const std::vector<MarkerDetection> found =
      previous_ ? detector_->Track(gray, *previous_, marker_.id, &full) : detector_->Detect(gray);
  if (full) ++counters_.full_frame;
  std::optional<MarkerObservation> out;
  bool seen = false;
  for (const MarkerDetection& d : found) {
    if (d.id != marker_.id) continue;
    seen = true;
    const MarkerPoseResult pose =
        EstimateMarkerPose(camera_, d.corners, marker_.size, pose_options_, prior_X_CM ? prior_X_CM : prior_);
    if (!pose.Trusted()) continue;
    out = MarkerObservation{pose.X_CM, pose.covariance, d.corners};
    break;
  }
  if (seen) ++counters_.found;
  if (out) {
    ++counters_.trusted;
    previous_ = out->corners;
    prior_ = out->X_CM;
  } else {
    Reset();
  }
  return out;
}

}  // namespace fpr::vision
