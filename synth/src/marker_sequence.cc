#include "fpr/synth/marker_sequence.h"

#include <cmath>
#include <numbers>
#include <random>

#include "fpr/io/sequence.h"

namespace fpr::synth {

namespace {
constexpr double kPi = std::numbers::pi;

// Two sinusoids of incommensurate frequencies, in [-1, 1].
double Wave(double t, double f, double phase_a, double phase_b) {
  return 0.6 * std::sin(2 * kPi * f * t + phase_a) + 0.4 * std::sin(2 * kPi * 2.37 * f * t + phase_b);
}
}  // namespace

RenderOptions MarkerSequenceOptions::DefaultRender() {
  RenderOptions o;
  o.noise_sigma = 4.0;
  return o;
}

io::Extrinsics MarkerSequenceOptions::NominalExtrinsics() {
  io::Extrinsics e;
  // Camera: optical axis z_C along the body's z (up, along the thrust),
  // image x along -y_B (to the right when looking up from behind).
  e.X_BC.linear() = Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  e.X_BC.translation() = Eigen::Vector3d(0, 0, 0.05);
  // Marker: printed face towards the drones below (z_M down), 2 cm under P.
  e.X_PM.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  e.X_PM.translation() = Eigen::Vector3d(0, 0, -0.02);
  return e;
}

MarkerSequence::MarkerSequence(vision::CameraModel camera, MarkerSequenceOptions options)
    : options_(std::move(options)),
      renderer_(std::move(camera), vision::MakeMarkerBitmap(options_.marker), options_.marker.size) {
  std::mt19937_64 rng(options_.seed);
  std::uniform_real_distribution<double> u(0, 2 * kPi);
  for (double& p : phase_) p = u(rng);
}

Pose MarkerSequence::PoseAt(double t) const {
  const MarkerSequenceOptions& o = options_;
  const double s = o.speed;
  const double mid = 0.5 * (o.min_distance_m + o.max_distance_m);
  const double half = 0.5 * (o.max_distance_m - o.min_distance_m);
  const double distance = mid + half * Wave(t, 0.11 * s, phase_[0], phase_[1]);
  // Tilt magnitude in [0, max] about an axis that turns slowly in the plane.
  const double tilt = o.max_tilt_deg * kDeg * 0.5 * (1 + Wave(t, 0.17 * s, phase_[2], phase_[3]));
  const double axis_angle = phase_[4] + 2 * kPi * 0.05 * s * t;
  const double yaw = kPi * Wave(t, 0.07 * s, phase_[5], phase_[6]);
  Pose X = Pose::Identity();
  X.linear() = (Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(axis_angle), std::sin(axis_angle), 0)))
                   .toRotationMatrix();
  X.translation() =
      Eigen::Vector3d(o.max_offset * distance * Wave(t, 0.13 * s, phase_[7], phase_[8]),
                      0.75 * o.max_offset * distance * Wave(t, 0.19 * s, phase_[9], phase_[10]), distance);
  return X;
}

MarkerFrame MarkerSequence::Frame(int index) const {
  MarkerFrame f;
  const double t = index / options_.rate_hz;
  f.t_ns = NsFromSeconds(t);
  f.X_CM = PoseAt(t);
  f.corners = renderer_.ProjectCorners(f.X_CM);
  RenderOptions r = options_.render;
  r.seed = options_.seed * 1000003u + static_cast<std::uint64_t>(index);
  const double e = 0.5 * options_.exposure_s;
  f.image = e > 0 ? renderer_.Render(PoseAt(t - e), PoseAt(t + e), r) : renderer_.Render(f.X_CM, r);
  return f;
}

int WriteMarkerSequence(const vision::CameraModel& camera, const MarkerSequenceOptions& options,
                        const std::string& dir) {
  io::SequenceMeta meta;
  meta.marker = options.marker;
  meta.camera_rate_hz = options.rate_hz;
  meta.description = "synthetic marker sequence, seed " + std::to_string(options.seed);
  const MarkerSequence sequence(camera, options);  // checks the marker before anything is written
  io::SequenceWriter writer(dir, meta, camera, options.extrinsics);
  int in_view = 0;
  for (int i = 0; i < sequence.size(); ++i) {
    const MarkerFrame f = sequence.Frame(i);
    writer.AddFrame(f.t_ns, f.image);
    // X_PB = X_PM X_MC X_CB.
    writer.AddGroundTruth(f.t_ns,
                          Compose(Compose(options.extrinsics.X_PM, Inverse(f.X_CM)), Inverse(options.extrinsics.X_BC)));
    in_view += AllCornersInView(f.corners, camera) ? 1 : 0;
  }
  writer.Finish();
  return in_view;
}

}  // namespace fpr::synth
