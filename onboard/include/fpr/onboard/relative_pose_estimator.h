// One quadrotor's relative-pose estimation as it runs on board (paper section
// 3): its camera frames through the marker front end (MarkerTracker), each
// marker pose turned into X_PB by the calibrated transforms (eq. 14-15), fused
// with its gyro by the relative-pose filter (eq. 16-21). fpr-replay, the
// vision-in-the-loop simulator and the flight program run this same object;
// they differ only in where frames and gyro samples come from.
//
// The module sits above vision and estimation (which do not know each other)
// so that neither has to depend on the other. Time comes in as stamps.
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "fpr/common/pose.h"
#include "fpr/common/time.h"
#include "fpr/estimation/relative_pose_filter.h"
#include "fpr/estimation/relative_pose_measurement.h"
#include "fpr/vision/marker_tracker.h"

namespace fpr::onboard {

struct FrameResult {
  bool marker = false;                               // found and trusted
  std::optional<estimation::RelativePose> measured;  // X_PB from this frame (eq. 15)
  estimation::MeasurementOutcome outcome = estimation::MeasurementOutcome::kDroppedOutOfOrder;  // when measured
};

class RelativePoseEstimator {
 public:
  // X_BC: the camera in the body frame; X_PM: the marker in the platform frame
  // (both calibrated, io::Extrinsics). Throws ConfigError for an unknown
  // marker family.
  RelativePoseEstimator(const vision::CameraModel& camera, const vision::MarkerSpec& marker, const Pose& X_BC,
                        const Pose& X_PM, const estimation::RelativePoseFilterConfig& filter = {},
                        const vision::DetectorOptions& detector = {});

  void AddGyro(TimeNs t_ns, const Eigen::Vector3d& w_WB_B) { filter_.AddGyro(t_ns, w_WB_B); }
  // A frame exposed at t_exposure_ns (mid-exposure), delivered now.
  FrameResult AddFrame(TimeNs t_exposure_ns, const cv::Mat& gray);

  estimation::FilterEstimate Estimate(TimeNs t_ns) const { return filter_.Estimate(t_ns); }
  const estimation::RelativePoseFilter& filter() const { return filter_; }
  const vision::MarkerTrackerCounters& vision_counters() const { return tracker_.counters(); }

 private:
  vision::MarkerTracker tracker_;
  Pose X_BC_, X_PM_;
  estimation::RelativePoseFilter filter_;
};

}  // namespace fpr::onboard
