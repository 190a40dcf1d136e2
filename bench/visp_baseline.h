// ViSP's vpDetectorAprilTag with its defaults (tag36h11), behind a C++17-clean
// header: ViSP 3.5's headers do not compile as C++20 (vision/src/visp_camera_xml.h).
#pragma once

#include <memory>

namespace fpr::bench {

class VispBaseline {
 public:
  VispBaseline();
  ~VispBaseline();
  // Corners of tag 0 as ViSP gives them (its order, its pixel convention).
  bool DetectId0(const unsigned char* gray, int width, int height, int stride, double u[4], double v[4]);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fpr::bench
