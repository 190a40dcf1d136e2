// Shared scene helpers of the vision tests: the shipped camera and random
// marker poses in its view.
#pragma once

#include <random>

#include "fpr/common/pose.h"
#include "fpr/vision/camera_model.h"

namespace fpr::test {

// data/cameras/rpi-v2-640x480.yaml, the default camera.
vision::CameraModel ShippedCamera();
// The intrinsics (focal lengths, principal point, distortion) agree exactly.
void ExpectSameIntrinsics(const vision::CameraModel& got, const vision::CameraModel& want);

// X_CM of a marker facing the camera at `distance`, tilted by `tilt_deg` about
// a random in-plane axis, turned randomly about its normal, and placed
// randomly in the view (within 15 % / 10 % of the distance sideways).
Pose RandomMarkerPose(std::mt19937& rng, double distance, double tilt_deg);

}  // namespace fpr::test
