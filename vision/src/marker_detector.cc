#include "fpr/vision/marker_detector.h"

#include <algorithm>
#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "aruco_dictionary.h"
#include "fpr/common/config.h"
#include "fpr/vision/marker.h"
#include "visp_apriltag.h"

namespace fpr::vision {

namespace {

class ArucoDetector final : public MarkerDetector {
 public:
  ArucoDetector(const std::string& family, const CameraModel& camera, const DetectorOptions& options,
                cv::Ptr<cv::aruco::Dictionary> dictionary, bool apriltag_dictionary)
      : MarkerDetector(family, camera, options, dictionary->markerSize + 2),
        dictionary_(std::move(dictionary)),
        apriltag_dictionary_(apriltag_dictionary),
        parameters_(cv::aruco::DetectorParameters::create()) {
    // Corners are refined by RefineMarkerCorners; OpenCV's own refinements are
    // biased (measured: docs/vision.md).
    parameters_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
  }

 protected:
  std::vector<MarkerDetection> DetectRaw(const cv::Mat& image) const override {
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(image, dictionary_, corners, ids, parameters_);
    std::vector<MarkerDetection> out;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      MarkerDetection d;
      d.id = ids[k];
      for (int c = 0; c < 4; ++c) {
        // OpenCV < 5 lists AprilTag-dictionary corners rotated by 180 degrees
        // relative to the official tag images (checked against them): rotate the list by two.
        const int src = apriltag_dictionary_ ? (c + 2) % 4 : c;
        d.raw_corners[static_cast<std::size_t>(c)] = {corners[k][static_cast<std::size_t>(src)].x,
                                                      corners[k][static_cast<std::size_t>(src)].y};
      }
      out.push_back(d);
    }
    return out;
  }

 private:
  cv::Ptr<cv::aruco::Dictionary> dictionary_;
  bool apriltag_dictionary_;
  cv::Ptr<cv::aruco::DetectorParameters> parameters_;
};

class AprilTagDetector final : public MarkerDetector {
 public:
  AprilTagDetector(const std::string& family, const CameraModel& camera, const DetectorOptions& options, int modules,
                   std::unique_ptr<internal::VispAprilTag> backend)
      : MarkerDetector(family, camera, options, modules), backend_(std::move(backend)) {}

 protected:
  std::vector<MarkerDetection> DetectRaw(const cv::Mat& image) const override {
    std::vector<MarkerDetection> out;
    for (const internal::VispTag& tag :
         backend_->Detect(image.data, image.cols, image.rows, static_cast<int>(image.step[0]))) {
      MarkerDetection d;
      d.id = tag.id;
      // ViSP lists the corners bottom-left, bottom-right, top-right, top-left as
      // printed (measured against rendered tags in marker_detector_test).
      // AprilTag puts pixel centres at +0.5 where we put them at integers
      // (measured: ViSP's corners sit 0.50 px right of and below the truth on
      // rendered tags, and match ViSP's benchmark ground truth, which uses its
      // convention): shift once, here at the boundary.
      constexpr int kFromVisp[4] = {3, 2, 1, 0};
      for (int c = 0; c < 4; ++c) {
        d.raw_corners[static_cast<std::size_t>(c)] = {tag.u[kFromVisp[c]] - 0.5, tag.v[kFromVisp[c]] - 0.5};
      }
      out.push_back(d);
    }
    return out;
  }

 private:
  std::unique_ptr<internal::VispAprilTag> backend_;
};

}  // namespace

MarkerDetector::MarkerDetector(std::string family, CameraModel camera, DetectorOptions options, int modules)
    : family_(std::move(family)), camera_(std::move(camera)), options_(options), modules_(modules) {}

std::unique_ptr<MarkerDetector> MarkerDetector::Create(const std::string& family, const CameraModel& camera,
                                                       const DetectorOptions& options) {
  const MarkerBackend backend = BackendOf(family, options.dictionary_file);  // throws for unknown names
  if (backend == MarkerBackend::kAruco) {
    const bool apriltag_dictionary = options.dictionary_file.empty() && family.rfind("aruco:DICT_APRILTAG_", 0) == 0;
    return std::make_unique<ArucoDetector>(
        family, camera, options, internal::ArucoDictionary(family, options.dictionary_file), apriltag_dictionary);
  }
  DetectorOptions effective = options;
  // Edge refinement needs white around the black square; other layouts keep
  // the backend's corners (shifted to our pixel convention).
  effective.refine_corners = options.refine_corners && HasWhiteSurroundedBorder(family);
  // A light blur before the quad search stops sensor noise from making
  // thousands of candidate clusters: on the prototype-like bench sequence
  // (noise sigma 4) it cut the full-frame time from 8.9 to 1.8 ms at the same
  // detection rate and accuracy (bench/vision_bench.cc). It also blurs the
  // corners, so only where the refinement measures them again; and unconfirmed
  // candidates cannot be dropped without it (family_sweep_test: tagCircle21h7
  // decoded 3 false tags from noise in 5 frames with the blur, 1 without).
  auto visp = internal::VispAprilTag::Create(family, effective.refine_corners ? 0.8f : 0.0f);
  if (!visp) throw ConfigError("marker family '" + family + "' is not supported by ViSP's AprilTag detector");
  const MarkerBitmap bitmap = MakeMarkerBitmap(MarkerSpec{family, 0, 1.0, ""}, 2);
  {
    // Debian's ViSP 3.5 is built without AprilTag's "big" families (41h12,
    // 48h12, 49h12, 52h13): its detector then finds nothing, silently. Probe it
    // once with a clean image of tag 0 so that a user learns it here.
    constexpr int kPx = 8;
    cv::Mat probe(bitmap.modules * kPx, bitmap.modules * kPx, CV_8UC1);
    for (int r = 0; r < probe.rows; ++r) {
      for (int c = 0; c < probe.cols; ++c) probe.at<std::uint8_t>(r, c) = bitmap.At(r / kPx, c / kPx) ? 230 : 20;
    }
    if (visp->Detect(probe.data, probe.cols, probe.rows, static_cast<int>(probe.step[0])).empty()) {
      throw ConfigError("marker family '" + family +
                        "': the installed ViSP cannot detect it (built without AprilTag's big families); use "
                        "tag36h11, tag25h9, tag16h5, tagCircle21h7 or an aruco: dictionary");
    }
  }
  return std::make_unique<AprilTagDetector>(family, camera, effective, bitmap.black_modules, std::move(visp));
}

std::vector<MarkerDetection> MarkerDetector::Track(const cv::Mat& gray, const MarkerCorners& predicted, int id,
                                                   bool* used_full_frame, double margin) const {
  double u0 = predicted[0].x(), u1 = u0, v0 = predicted[0].y(), v1 = v0;
  for (const auto& c : predicted) {
    u0 = std::min(u0, c.x());
    u1 = std::max(u1, c.x());
    v0 = std::min(v0, c.y());
    v1 = std::max(v1, c.y());
  }
  const double grow_u = margin * (u1 - u0) + 4.0;
  const double grow_v = margin * (v1 - v0) + 4.0;
  const cv::Rect roi(static_cast<int>(std::floor(u0 - grow_u)), static_cast<int>(std::floor(v0 - grow_v)),
                     static_cast<int>(std::ceil(u1 - u0 + 2 * grow_u)),
                     static_cast<int>(std::ceil(v1 - v0 + 2 * grow_v)));
  if (used_full_frame) *used_full_frame = false;
  if (predicted[0].allFinite() && !roi.empty()) {
    std::vector<MarkerDetection> found = Detect(gray, roi);
    for (const MarkerDetection& d : found) {
      if (d.id == id) return found;
    }
  }
  if (used_full_frame) *used_full_frame = true;
  return Detect(gray);
}

std::vector<MarkerDetection> MarkerDetector::Detect(const cv::Mat& gray, const cv::Rect& roi) const {
  if (gray.empty() || gray.type() != CV_8UC1) {
    throw std::invalid_argument("MarkerDetector::Detect: expected a non-empty 8-bit grey image");
  }
  const cv::Rect full(0, 0, gray.cols, gray.rows);
  const cv::Rect region = roi.empty() ? full : (roi & full);
  if (region.empty()) return {};
  const cv::Mat view = gray(region);
  std::vector<MarkerDetection> found;
  // Without refinement the backend's corners are the result: full resolution.
  const int k = options_.refine_corners ? std::max(1, options_.decimation) : 1;
  if (k > 1 && view.cols >= 32 * k && view.rows >= 32 * k) {
    // A whole number of k x k blocks, so that block (i, j) of the small image
    // averages full-resolution pixels k i .. k i + k - 1 exactly.
    cv::Mat small;
    cv::resize(view(cv::Rect(0, 0, view.cols - view.cols % k, view.rows - view.rows % k)), small,
               cv::Size(view.cols / k, view.rows / k), 0, 0, cv::INTER_AREA);
    found = DetectRaw(small);
    // Pixel centres at integers (docs/frames.md): small pixel i is centred on
    // full-resolution coordinate k i + (k - 1) / 2.
    for (MarkerDetection& d : found) {
      for (auto& c : d.raw_corners) c = k * c + Eigen::Vector2d::Constant(0.5 * (k - 1));
      d.search_scale = k;
    }
  }
  if (found.empty()) found = DetectRaw(view);
  std::vector<MarkerDetection> out;
  out.reserve(found.size());
  for (MarkerDetection& d : found) {
    for (auto& c : d.raw_corners) c += Eigen::Vector2d(region.x, region.y);
    d.corners = d.raw_corners;
    if (options_.refine_corners) {
      const CornerRefinementResult r = RefineMarkerCorners(gray, camera_, d.raw_corners, modules_, options_.refinement);
      d.refined = r.ok;
      if (r.ok) {
        d.corners = r.corners;
        d.edge_rms_px = r.edge_rms_px;
      }
      if (!r.ok && options_.drop_unconfirmed) continue;
    }
    out.push_back(d);
  }
  return out;
}

}  // namespace fpr::vision
