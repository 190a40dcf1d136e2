// Internal boundary to ViSP's AprilTag detector. ViSP 3.5's headers do not
// compile as C++20 (vpArray2D declares constructors as `vpArray2D<Type>()`,
// which C++20 forbids), so the one file that includes them is built as C++17
// and talks to the rest of vision through this C++17-clean header.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace fpr::vision::internal {

struct VispTag {
  int id = -1;
  double u[4] = {0, 0, 0, 0};  // corners as ViSP lists them, pixels (column)
  double v[4] = {0, 0, 0, 0};  // (row)
};

class VispAprilTag {
 public:
  // Null when ViSP has no such family. `quad_sigma`: Gaussian blur (pixels)
  // before the quad search, 0 for none.
  static std::unique_ptr<VispAprilTag> Create(const std::string& family, float quad_sigma);
  virtual ~VispAprilTag() = default;
  // gray: 8-bit rows of `width` pixels, `stride` bytes apart.
  virtual std::vector<VispTag> Detect(const unsigned char* gray, int width, int height, int stride) = 0;
};

}  // namespace fpr::vision::internal
