#include "fpr/onboard/relative_pose_estimator.h"

namespace fpr::onboard {

RelativePoseEstimator::RelativePoseEstimator(const vision::CameraModel& camera, const vision::MarkerSpec& marker,
                                             const Pose& X_BC, const Pose& X_PM,
                                             const estimation::RelativePoseFilterConfig& filter,
                                             const vision::DetectorOptions& detector)
    : tracker_(camera, marker, detector), X_BC_(X_BC), X_PM_(X_PM), filter_(filter) {}

FrameResult RelativePoseEstimator::AddFrame(TimeNs t_exposure_ns, const cv::Mat& gray) {
  FrameResult r;
  // The planar ambiguity is settled by the filter's prediction at the
  // exposure, X_CM = X_CB X_BP X_PM, when it has one.
  std::optional<Pose> prior_X_CM;
  if (const std::optional<Pose> X_PB = filter_.PredictionAt(t_exposure_ns)) {
    prior_X_CM = Compose(Compose(Inverse(X_BC_), Inverse(*X_PB)), X_PM_);
  }
  const auto seen = tracker_.Process(gray, prior_X_CM);
  if (!seen) return r;
  r.marker = true;
  r.measured = estimation::RelativePoseFromMarker(seen->X_CM, seen->covariance, X_BC_, X_PM_);
  r.outcome = filter_.AddMeasurement(t_exposure_ns, *r.measured);
  return r;
}

}  // namespace fpr::onboard
