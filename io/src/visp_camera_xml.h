// Internal boundary to ViSP's camera XML parser. ViSP 3.5's headers do not
// compile as C++20 (vpArray2D declares constructors as `vpArray2D<Type>()`,
// which C++20 forbids), so the one file that includes them is built as C++17
// and talks to the rest of the toolkit through this plain, C++17-clean header.
#pragma once

#include <string>

namespace fpr::io::internal {

struct VispCameraXml {
  std::string name;
  unsigned width = 0;
  unsigned height = 0;
  double px = 0.0, py = 0.0, u0 = 0.0, v0 = 0.0;
  bool has_distortion = false;
  double kud = 0.0;  // undistorted -> distorted radial coefficient
  double kdu = 0.0;  // distorted -> undistorted (written only)
};

// False with `error` set when no perspective model can be read.
// Writes both of ViSP's perspective models (without and with distortion)
// through vpXmlParserCamera::save. False with `error` set on failure.
bool WriteVispCameraXml(const std::string& path, const VispCameraXml& camera, std::string& error);

bool ReadVispCameraXml(const std::string& path, const std::string& camera_name, VispCameraXml& out, std::string& error);

}  // namespace fpr::io::internal
