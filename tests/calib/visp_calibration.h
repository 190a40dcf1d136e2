// ViSP's vpCalibration as an independent reference for the intrinsics on
// real images (C++17 file: ViSP 3.5's headers are not C++20).
#pragma once

#include <array>
#include <vector>

namespace fpr::test {

struct VispIntrinsics {
  double px = 0, py = 0, u0 = 0, v0 = 0, kud = 0;
  double reprojection_error = 0;
};

// One view's 3-D board points (m) and their pixels (u, v).
struct VispView {
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<double, 2>> pixels;
};

// Per-view Lagrange + virtual visual servoing, then computeCalibrationMulti
// with CALIB_VIRTUAL_VS_DIST (one radial
// term, as plumb_bob with k1 alone). False when ViSP fails.
bool VispCalibrate(const std::vector<VispView>& views, int width, int height, VispIntrinsics& out);

}  // namespace fpr::test
