// Camera intrinsics files: ROS camera_info YAML (read and write) and ViSP's XML
// (read, through ViSP's own parser). docs/formats.md.
#pragma once

#include <string>

#include "fpr/vision/camera_model.h"

namespace fpr::io {

// ROS camera_info YAML: image_width, image_height, camera_name, camera_matrix,
// distortion_model (plumb_bob), distortion_coefficients, rectification_matrix,
// projection_matrix. Throws ConfigError naming the file, key and problem.
vision::CameraModel LoadCameraInfoYaml(const std::string& path);
vision::CameraModel CameraInfoFromYaml(const std::string& text, const std::string& source_name);

// Writes camera_info YAML (projection_matrix = [K | 0], rectification identity:
// a monocular, unrectified camera). Throws ConfigError if the file cannot be written.
void SaveCameraInfoYaml(const vision::CameraModel& camera, const std::string& path);
std::string CameraInfoToYaml(const vision::CameraModel& camera);

// ViSP camera XML (vpXmlParserCamera). `camera_name` empty takes the first
// camera. perspectiveProjWithDistortion maps to plumb_bob k1 = kud (ViSP's
// u = u0 + px x (1 + kud r^2)); without distortion all coefficients are 0.
// Kannala-Brandt models are rejected (not plumb_bob).
vision::CameraModel LoadVispXml(const std::string& path, const std::string& camera_name = "");

// Writes ViSP camera XML, both perspective models. ViSP's distortion has one
// radial term each way (u = u0 + px x (1 + kud r^2) from undistorted x, and
// kdu for the inverse), plumb_bob has five: kud and kdu are least-squares
// fits over the image, and the largest pixel error of each fit is returned
// (0 without distortion). Throws ConfigError if the file cannot be written.
struct VispXmlFit {
  double kud = 0, kdu = 0;
  double max_error_kud_px = 0, max_error_kdu_px = 0;
};
VispXmlFit SaveVispXml(const vision::CameraModel& camera, const std::string& path);

// By extension: .yaml / .yml -> camera_info, .xml -> ViSP.
vision::CameraModel LoadCamera(const std::string& path);

}  // namespace fpr::io
