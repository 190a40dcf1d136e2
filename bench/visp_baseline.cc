// Built as C++17: see visp_baseline.h.
#include "visp_baseline.h"

#include <visp3/core/vpImage.h>
#include <visp3/detection/vpDetectorAprilTag.h>
#include <cstring>

namespace fpr::bench {

struct VispBaseline::Impl {
  vpDetectorAprilTag detector{vpDetectorAprilTag::TAG_36h11};
  vpImage<unsigned char> image;
};

VispBaseline::VispBaseline() : impl_(std::make_unique<Impl>()) {}
VispBaseline::~VispBaseline() = default;

bool VispBaseline::DetectId0(const unsigned char* gray, int width, int height, int stride, double u[4], double v[4]) {
  impl_->image.resize(static_cast<unsigned>(height), static_cast<unsigned>(width));
  for (int r = 0; r < height; ++r) {
    std::memcpy(impl_->image[static_cast<unsigned>(r)], gray + r * stride, static_cast<std::size_t>(width));
  }
  if (!impl_->detector.detect(impl_->image)) return false;
  const std::vector<int> ids = impl_->detector.getTagsId();
  for (std::size_t k = 0; k < impl_->detector.getNbObjects(); ++k) {
    if (ids[k] != 0) continue;
    const std::vector<vpImagePoint> p = impl_->detector.getPolygon(k);
    for (int j = 0; j < 4; ++j) {
      u[j] = p[static_cast<std::size_t>(j)].get_u();
      v[j] = p[static_cast<std::size_t>(j)].get_v();
    }
    return true;
  }
  return false;
}

}  // namespace fpr::bench
