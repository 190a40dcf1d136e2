// Built as C++17: see visp_apriltag.h.
#include "visp_apriltag.h"

#include <visp3/core/vpImage.h>
#include <visp3/detection/vpDetectorAprilTag.h>

#include <cstring>
#include <mutex>

namespace fpr::vision::internal {

namespace {

bool FamilyOf(const std::string& name, vpDetectorAprilTag::vpAprilTagFamily& family) {
  static const struct {
    const char* name;
    vpDetectorAprilTag::vpAprilTagFamily family;
  } kFamilies[] = {
      {"tag36h11", vpDetectorAprilTag::TAG_36h11},
      {"tag36h10", vpDetectorAprilTag::TAG_36h10},
      {"tag25h9", vpDetectorAprilTag::TAG_25h9},
      {"tag16h5", vpDetectorAprilTag::TAG_16h5},
      {"tagCircle21h7", vpDetectorAprilTag::TAG_CIRCLE21h7},
      {"tagCircle49h12", vpDetectorAprilTag::TAG_CIRCLE49h12},
      {"tagCustom48h12", vpDetectorAprilTag::TAG_CUSTOM48h12},
      {"tagStandard41h12", vpDetectorAprilTag::TAG_STANDARD41h12},
      {"tagStandard52h13", vpDetectorAprilTag::TAG_STANDARD52h13},
  };
  for (const auto& f : kFamilies) {
    if (name == f.name) {
      family = f.family;
      return true;
    }
  }
  return false;
}

class Impl final : public VispAprilTag {
 public:
  Impl(vpDetectorAprilTag::vpAprilTagFamily family, float quad_sigma) : detector_(family) {
    detector_.setAprilTagNbThreads(1);
    // No decimation inside: MarkerDetector already searches a 2x decimated
    // image first (the detection power of libapriltag's default quad_decimate 2
    // on the full image), and its refinement measures the corners at full
    // resolution.
    detector_.setAprilTagQuadDecimate(1.0f);
    detector_.setAprilTagQuadSigma(quad_sigma);
  }

  std::vector<VispTag> Detect(const unsigned char* gray, int width, int height, int stride) override {
    std::lock_guard<std::mutex> lock(mutex_);  // vpDetectorAprilTag keeps state between calls
    image_.resize(static_cast<unsigned>(height), static_cast<unsigned>(width));
    for (int r = 0; r < height; ++r)
      std::memcpy(image_[static_cast<unsigned>(r)], gray + r * stride, static_cast<std::size_t>(width));
    std::vector<VispTag> out;
    if (!detector_.detect(image_)) return out;
    const std::vector<int> ids = detector_.getTagsId();
    for (std::size_t k = 0; k < detector_.getNbObjects(); ++k) {
      const std::vector<vpImagePoint> polygon = detector_.getPolygon(k);
      if (polygon.size() != 4 || k >= ids.size()) continue;
      VispTag tag;
      tag.id = ids[k];
      for (int c = 0; c < 4; ++c) {
        tag.u[c] = polygon[static_cast<std::size_t>(c)].get_u();
        tag.v[c] = polygon[static_cast<std::size_t>(c)].get_v();
      }
      out.push_back(tag);
    }
    return out;
  }

 private:
  vpDetectorAprilTag detector_;
  vpImage<unsigned char> image_;
  std::mutex mutex_;
};

}  // namespace

std::unique_ptr<VispAprilTag> VispAprilTag::Create(const std::string& family, float quad_sigma) {
  vpDetectorAprilTag::vpAprilTagFamily f;
  if (!FamilyOf(family, f)) return nullptr;
  return std::make_unique<Impl>(f, quad_sigma);
}

}  // namespace fpr::vision::internal
