// Synthetic flight sequences for one quadrotor of an FPR: the relative motion
// between the quadrotor and the platform as in flight, its IMU and camera, as a
// sequence dataset (docs/formats.md) that fpr-replay and the estimation
// tests read.
//
// Truth: the platform hovers with a slow tilt and drift, the drone's leg angle
// drifts within the leg-angle range, the drone's attitude oscillates as under a
// tuned attitude loop (facing the platform, whose marker its camera sees) with
// motor vibration on top; the drone's position follows from the leg (the
// model's IGM, eq. 2-3). Sensors: gyro at 250 Hz with white noise and a bias
// random walk, the autopilot's roll/pitch/yaw with noise (yaw in its own
// drifting level frame), body velocity with 0.05 m/s noise per axis (the
// paper's appendix), the camera at 20 Hz rendered with the motion blur of each
// exposure and delivered `camera_latency_s` later, occasional missing
// detections (the marker hidden) and false ones (the marker drawn at a wrong
// pose, as a reflection or a second marker would). Seeded and reproducible.
#pragma once

#include <optional>

#include <string>

#include "fpr/io/extrinsics.h"
#include "fpr/model/robot_description.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/camera_model.h"
#include "fpr/vision/marker.h"

namespace fpr::synth {

struct FlightSequenceOptions {
  std::optional<vision::MarkerSpec> marker;  // the robot file's unless set

  int leg = 0;  // which quadrotor
  double duration_s = 30.0;
  double camera_rate_hz = 20.0;
  double imu_rate_hz = 250.0;
  double exposure_s = 0.008;
  double camera_latency_s = 0.05;
  std::uint64_t seed = 1;
  // Motion.
  // Within the robot's 35-65 degree range; wider, the marker leaves the view
  // of the nominal mount at the extremes (the "wide-legs" scenario's problem).
  double leg_min_deg = 40.0, leg_max_deg = 60.0;
  double leg_drift_hz = 0.03;
  double platform_tilt_deg = 4.0;       // slow platform roll/pitch amplitude
  double attitude_amplitude_deg = 4.0;  // attitude-loop oscillation of the drone
  double attitude_frequency_hz = 1.2;
  double vibration_rad_s = 0.3;  // motor vibration seen by the gyro
  double vibration_hz = 73.0;
  // Sensors.
  double gyro_noise_rad_s = 0.005;  // per sample
  double gyro_bias_rad_s = 0.01;    // initial, per axis (random sign)
  double gyro_bias_walk = 5e-4;     // rad/s/sqrt(s)
  double attitude_noise_deg = 0.3;
  double yaw_offset_rad = 0.7;  // the autopilot's level frame vs W
  double yaw_drift_rad_s = 0.002;
  double velocity_noise_m_s = 0.05;
  // Detections.
  double missing_fraction = 0.02;
  double false_fraction = 0.02;
  double dropout_start_s = -1.0;  // a long dropout (marker hidden), < 0 for none
  double dropout_s = 0.0;
  RenderOptions render = Render(4.0);

  static RenderOptions Render(double noise_sigma);
  // "paper-like" (the defaults), "fast" (3x faster attitude loop at twice the
  // amplitude, faster legs), "low-light" (dark, low contrast, noisy, 20 ms
  // exposures), "dropouts" (two long marker losses). Throws ConfigError for
  // another name.
  static FlightSequenceOptions Preset(const std::string& name);
};

// The robot file's marker (family, id, size) as the vision code takes it.
vision::MarkerSpec MarkerSpecOf(const model::RobotDescription& robot);

// The camera mount of the synthetic drone: 5 cm ahead of and above B, its
// optical axis on the marker at the nominal configuration (the drone facing
// the platform), image x to the drone's right; X_PM is the robot file's.
io::Extrinsics FlightExtrinsics(const model::RobotDescription& robot, int leg);

struct FlightSequenceSummary {
  int frames = 0, in_view = 0, hidden = 0, false_pose = 0, imu_samples = 0;
};

// Writes the sequence into a new folder `dir` (robot.yaml copied from
// `robot_file`). Throws ConfigError for bad options or an unwritable folder.
FlightSequenceSummary WriteFlightSequence(const vision::CameraModel& camera, const std::string& robot_file,
                                          const FlightSequenceOptions& options, const std::string& dir);

}  // namespace fpr::synth
