// What the calibration tests share: the nominal camera and one board of
// each renderable type (circle grids are not rendered).
#pragma once

#include <string>

#include "fpr/io/camera_io.h"

namespace fpr::calib::test_data {

inline constexpr const char* kRenderableBoards[] = {"chessboard:9x6:0.025", "charuco:7x5:0.04:0.03",
                                                    "aprilgrid:5x4:0.03:0.3"};

inline vision::CameraModel Camera() {
  return io::LoadCameraInfoYaml(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
}

}  // namespace fpr::calib::test_data
