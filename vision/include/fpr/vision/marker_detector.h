// Marker detection behind one interface, whatever the backend: AprilTag
// families through ViSP's vpDetectorAprilTag, ArUco dictionaries through
// OpenCV's aruco module. Backend corners are converted to the marker frame M's
// order (top-left, top-right, bottom-right, bottom-left as printed) and then,
// by default, refined by RefineMarkerCorners, so that every backend delivers
// the same corner quality.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "fpr/vision/camera_model.h"
#include "fpr/vision/corner_refinement.h"

namespace fpr::vision {

struct MarkerDetection {
  int id = -1;
  MarkerCorners corners = ZeroCorners();      // refined when refinement succeeded, else the backend's
  MarkerCorners raw_corners = ZeroCorners();  // the backend's, converted to M's order
  bool refined = false;
  double edge_rms_px = 0.0;  // from the refinement
  int search_scale = 1;      // decimation of the search that found it (DetectorOptions::decimation or 1)
};

struct DetectorOptions {
  // ArUco dictionary file (see MarkerSpec::dictionary_file); family "aruco:NAME".
  std::string dictionary_file;
  bool refine_corners = true;
  // With refinement on, drop candidates whose four edges it cannot confirm: a
  // real marker's black square has four straight dark-to-light edges, while
  // the quads that small-Hamming-distance families (tag16h5) decode out of
  // sensor noise do not (family_sweep_test: 28 such false tags in 5 frames,
  // none confirmed). Families without a white-surrounded square cannot be
  // confirmed and keep every detection.
  bool drop_unconfirmed = true;
  // Speed: the backend first searches the image shrunk by this factor (area
  // averaging), and the full-resolution image only when that finds nothing;
  // the refinement then measures the corners on the full-resolution image, so
  // accuracy is that of full resolution (bench/vision_bench.cc measures both).
  // 1 searches at full resolution only, as do families without refinement.
  int decimation = 2;
  CornerRefinementOptions refinement;
};

class MarkerDetector {
 public:
  // Throws ConfigError for an unknown family (the message lists the known ones).
  static std::unique_ptr<MarkerDetector> Create(const std::string& family, const CameraModel& camera,
                                                const DetectorOptions& options = {});
  virtual ~MarkerDetector() = default;

  // Every marker of the family in `gray` (CV_8UC1). A non-empty `roi` limits
  // the search to that rectangle (corners are still in full-image pixels).
  // Throws std::invalid_argument for an empty or non-8-bit image.
  std::vector<MarkerDetection> Detect(const cv::Mat& gray, const cv::Rect& roi = cv::Rect()) const;

  // Tracking: search the predicted region first (the bounding box of
  // `predicted` corners, grown by `margin` of its size on every side), and the
  // full frame when marker `id` is not found there. `used_full_frame` tells
  // which happened.
  std::vector<MarkerDetection> Track(const cv::Mat& gray, const MarkerCorners& predicted, int id,
                                     bool* used_full_frame = nullptr, double margin = 0.5) const;

  const std::string& family() const { return family_; }

 protected:
  MarkerDetector(std::string family, CameraModel camera, DetectorOptions options, int modules);
  // Backend: detections in `image` (a view of the search region), corners in
  // its own pixels, already in M's order.
  virtual std::vector<MarkerDetection> DetectRaw(const cv::Mat& image) const = 0;

 private:
  std::string family_;
  CameraModel camera_;
  DetectorOptions options_;
  int modules_;  // across the black square
};

}  // namespace fpr::vision
