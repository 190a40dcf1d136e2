// Synthetic marker sequences: a smooth random relative motion of the marker in
// the camera view, rendered frame by frame by the synthetic camera with the
// motion blur of each exposure, and written as a sequence dataset (docs/formats.md) with groundtruth.csv. The vision
// tests and benchmarks use the frames in memory; `WriteMarkerSequence` puts them on disk for fpr-detect
// --sequence and, later, replay.
#pragma once

#include <optional>
#include <string>

#include "fpr/common/pose.h"
#include "fpr/common/time.h"
#include "fpr/io/extrinsics.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/camera_model.h"
#include "fpr/vision/marker.h"

namespace fpr::synth {

struct MarkerSequenceOptions {
  vision::MarkerSpec marker{"aruco:ARUCO_MIP_36h12", 0, 0.109, ""};
  int frames = 200;
  double rate_hz = 20.0;
  double exposure_s = 0.008;  // the marker moves during it: motion blur
  std::uint64_t seed = 1;
  // Motion: distance along the optical axis, the marker's tilt away from
  // facing the camera, and how far off-centre it wanders (fraction of the
  // distance); every coordinate is a sum of two sinusoids of random phase.
  double min_distance_m = 0.8;
  double max_distance_m = 1.2;
  double max_tilt_deg = 50.0;
  double max_offset = 0.12;
  double speed = 1.0;  // scales every frequency (1: about 0.1-0.4 Hz)
  // Sensor effects of every frame (seed is replaced per frame).
  RenderOptions render = DefaultRender();
  // Where the camera and marker sit on the drone and platform; ground truth is
  // written as X_PB = X_PM X_MC X_CB.
  io::Extrinsics extrinsics = NominalExtrinsics();

  // Noise sigma 4, mild exposure variation: the prototype-like preset.
  static RenderOptions DefaultRender();
  // A camera 5 cm above the body centre looking up (along z_B) at the
  // platform; the marker 2 cm under P, facing down.
  static io::Extrinsics NominalExtrinsics();
};

struct MarkerFrame {
  TimeNs t_ns = 0;  // mid-exposure
  Pose X_CM;        // at t_ns
  cv::Mat image;
  std::optional<std::array<Eigen::Vector2d, 4>> corners;  // true projection at t_ns
};

class MarkerSequence {
 public:
  MarkerSequence(vision::CameraModel camera, MarkerSequenceOptions options);
  // Frame `index` (any order, reproducible: same options, same image).
  MarkerFrame Frame(int index) const;
  // The pose at time t (seconds from the start).
  Pose PoseAt(double t) const;
  int size() const { return options_.frames; }
  const vision::CameraModel& camera() const { return renderer_.camera(); }
  const MarkerSequenceOptions& options() const { return options_; }

 private:
  MarkerSequenceOptions options_;
  MarkerRenderer renderer_;
  double phase_[12];
};

// Renders every frame into a new sequence folder `dir`. Returns the number of
// frames whose marker is fully in view. Throws ConfigError for a folder that
// already holds a sequence or cannot be written.
int WriteMarkerSequence(const vision::CameraModel& camera, const MarkerSequenceOptions& options,
                        const std::string& dir);

}  // namespace fpr::synth
