// ViSP's vpHandEyeCalibration as an independent reference for the hand-eye
// tests. ViSP 3.5's headers are not C++20 (vision/src/visp_camera_xml.h), so
// the one file that includes them is built as C++17 behind this plain header.
#pragma once

#include <array>
#include <vector>

namespace fpr::test {

using Matrix4 = std::array<double, 16>;  // row-major homogeneous transform

// Eye-in-hand: cMo[i] the object in the camera, rMe[i] the end-effector in
// the robot base, both per pose; fills eMc, the camera in the end-effector.
// False when ViSP reports a failure. ViSP's own printing is silenced.
bool VispEyeInHand(const std::vector<Matrix4>& cMo, const std::vector<Matrix4>& rMe, Matrix4& eMc);

}  // namespace fpr::test
