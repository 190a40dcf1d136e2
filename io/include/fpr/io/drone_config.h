// One quadrotor's flight configuration (format fpr-drone/1, docs/formats.md
// and docs/flight.md): which leg it is, the robot, camera and extrinsics
// files, where its frames come from, its autopilot link and signing key, the
// DDS domain, and its limits. Paths are relative to the file. Every error
// names the file and the key.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace fpr::io {

struct DroneConfig {
  std::string source;  // the file
  int drone = 0;       // its leg index in the robot file
  std::string robot;   // paths, resolved
  std::string camera_calibration;
  std::string extrinsics;
  std::string filter;  // empty: the defaults
  // camera.source: "dds:TOPIC", "v4l2:DEVICE", "gst:PIPELINE" or "sequence:DIR".
  enum class CameraKind { kDds, kV4l2, kGstreamer, kSequence } camera_kind = CameraKind::kDds;
  std::string camera_location;  // the topic prefix, device, pipeline or folder (resolved)
  double camera_rate_hz = 20;
  // Seconds from mid-exposure to the stamp the source gives (V4L2: the
  // driver's buffer time) or, for GStreamer, to the frame's arrival.
  double camera_latency_s = 0;
  std::string autopilot_url = "udp://:14540";
  int autopilot_sysid = 1;
  std::string signing_key;  // empty: unsigned
  int domain = 0;
  // network.security: the key set (fpr-keys init) whose drone<i> this drone
  // is, or off (then security_off and the program says so at start).
  std::string security_keys;
  bool security_off = false;
  // Rates.
  double control_rate_hz = 50;
  double attitude_rate_hz = 250;
  // Limits and timeouts (the agent's and the supervisor's).
  double max_tilt_deg = 35;
  double peer_timeout_s = 0.1;
  double operator_timeout_s = 0.5;
  double camera_hold_s = 1.0;
  double frame_timeout_s = 0.5;
  double peer_land_after_s = 2.0;
  double operator_land_after_s = 5.0;
  double start_timeout_s = 5.0;
  double autopilot_timeout_s = 1.5;
  // The flight log: every k-th frame's image (0: none).
  int log_images_every = 10;
};

// Throws ConfigError naming the file and the key.
DroneConfig LoadDroneConfig(const std::string& path);

// A MAVLink signing key file: exactly 32 bytes, readable by its owner only
// (mode 0600 or 0400). Throws ConfigError naming the file and the fault.
std::array<std::uint8_t, 32> LoadSigningKey(const std::string& path);

}  // namespace fpr::io
