#include "fpr/io/drone_config.h"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "fpr/common/config.h"
#include "fpr/common/files.h"

namespace fpr::io {
namespace fs = std::filesystem;
namespace {

// A path in the file, relative to the file's folder, that must exist.
std::string ExistingPath(const ConfigNode& node, const fs::path& base) {
  const std::string text = node.AsString();
  const fs::path p = fs::path(text).is_absolute() ? fs::path(text) : base / text;
  if (!PathExists(p)) node.Fail("'" + text + "' does not exist (looked for " + p.lexically_normal().string() + ")");
  return p.lexically_normal().string();
}

}  // namespace

DroneConfig LoadDroneConfig(const std::string& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectOnlyKeys(
      {"format", "drone", "robot", "camera", "extrinsics", "filter", "autopilot", "network", "rates", "limits", "log"});
  if (root.GetString("format") != "fpr-drone/1") {
    root.Child("format").Fail("expected 'fpr-drone/1', got '" + root.GetString("format") + "'");
  }
  const fs::path base = fs::path(path).parent_path();
  DroneConfig c;
  c.source = path;
  c.drone = static_cast<int>(root.GetInt("drone", 0, 31));
  c.robot = ExistingPath(root.Child("robot"), base);
  c.extrinsics = ExistingPath(root.Child("extrinsics"), base);
  if (root.Has("filter")) c.filter = ExistingPath(root.Child("filter"), base);

  const ConfigNode camera = root.Child("camera");
  camera.ExpectOnlyKeys({"calibration", "source", "rate_hz", "latency_s"});
  c.camera_calibration = ExistingPath(camera.Child("calibration"), base);
  const ConfigNode source = camera.Child("source");
  const std::string s = source.AsString();
  const std::size_t colon = s.find(':');
  const std::string kind = colon == std::string::npos ? "" : s.substr(0, colon);
  c.camera_location = colon == std::string::npos ? "" : s.substr(colon + 1);
  if (kind == "dds") {
    c.camera_kind = DroneConfig::CameraKind::kDds;
  } else if (kind == "v4l2") {
    c.camera_kind = DroneConfig::CameraKind::kV4l2;
  } else if (kind == "gst") {
    c.camera_kind = DroneConfig::CameraKind::kGstreamer;
  } else if (kind == "sequence") {
    c.camera_kind = DroneConfig::CameraKind::kSequence;
    const fs::path p =
        fs::path(c.camera_location).is_absolute() ? fs::path(c.camera_location) : base / c.camera_location;
    if (!IsDirectory(p)) source.Fail("the sequence folder '" + c.camera_location + "' does not exist");
    c.camera_location = p.lexically_normal().string();
  } else {
    source.Fail("'" + s + "': expected dds:TOPIC, v4l2:DEVICE, gst:PIPELINE or sequence:DIR");
  }
  if (c.camera_location.empty()) source.Fail("'" + s + "' names no " + kind + " location");
  if (camera.Has("rate_hz")) c.camera_rate_hz = camera.GetDouble("rate_hz", Range::Closed(1, 240));
  if (camera.Has("latency_s")) c.camera_latency_s = camera.GetDouble("latency_s", Range::Closed(0, 1));

  const ConfigNode autopilot = root.Child("autopilot");
  autopilot.ExpectOnlyKeys({"url", "sysid", "signing_key", "timeout_s"});
  c.autopilot_url = autopilot.GetString("url");
  if (autopilot.Has("sysid")) c.autopilot_sysid = static_cast<int>(autopilot.GetInt("sysid", 1, 255));
  if (autopilot.Has("signing_key") && !autopilot.Child("signing_key").IsNull()) {
    c.signing_key = ExistingPath(autopilot.Child("signing_key"), base);
  }
  if (autopilot.Has("timeout_s")) c.autopilot_timeout_s = autopilot.GetDouble("timeout_s", Range::Closed(0.2, 10));

  // DDS Security is not optional by default: without it anyone on the
  // network could publish a zeta or an operator command. `off` says so.
  const std::string no_security =
      "network.security is missing: the key set fpr-keys init made (DDS Security: only the robot's certificates "
      "join, drone i writes only its own topics; docs/security.md), or 'off' to fly without it (anyone on the "
      "network could then command the robot)";
  if (!root.Has("network")) throw ConfigError(path + ": " + no_security);
  const ConfigNode network = root.Child("network");
  network.ExpectOnlyKeys({"domain", "security"});
  if (network.Has("domain")) c.domain = static_cast<int>(network.GetInt("domain", 0, 232));
  if (!network.Has("security")) network.Fail(no_security);
  const ConfigNode security = network.Child("security");
  if (security.IsScalar() && security.AsString() == "off") {
    c.security_off = true;
  } else {
    c.security_keys = ExistingPath(security, base);
    if (!IsDirectory(c.security_keys)) {
      security.Fail("'" + security.AsString() + "' is not a folder: expected the key set fpr-keys init made, or off");
    }
  }
  if (root.Has("rates")) {
    const ConfigNode rates = root.Child("rates");
    rates.ExpectOnlyKeys({"control_hz", "attitude_hz"});
    if (rates.Has("control_hz")) c.control_rate_hz = rates.GetDouble("control_hz", Range::Closed(10, 500));
    if (rates.Has("attitude_hz")) c.attitude_rate_hz = rates.GetDouble("attitude_hz", Range::Closed(10, 1000));
  }
  if (root.Has("limits")) {
    const ConfigNode limits = root.Child("limits");
    limits.ExpectOnlyKeys({"max_tilt_deg", "peer_timeout_s", "operator_timeout_s", "camera_hold_s", "frame_timeout_s",
                           "peer_land_after_s", "operator_land_after_s", "start_timeout_s"});
    const auto num = [&](const char* key, double& v, const Range& r) {
      if (limits.Has(key)) v = limits.GetDouble(key, r);
    };
    num("max_tilt_deg", c.max_tilt_deg, Range::Open(0, 90));
    num("peer_timeout_s", c.peer_timeout_s, Range::Positive());
    num("operator_timeout_s", c.operator_timeout_s, Range::Positive());
    num("camera_hold_s", c.camera_hold_s, Range::NonNegative());
    num("frame_timeout_s", c.frame_timeout_s, Range::Positive());
    num("peer_land_after_s", c.peer_land_after_s, Range::Positive());
    num("operator_land_after_s", c.operator_land_after_s, Range::Positive());
    num("start_timeout_s", c.start_timeout_s, Range::Positive());
  }
  if (root.Has("log")) {
    const ConfigNode log = root.Child("log");
    log.ExpectOnlyKeys({"images_every"});
    if (log.Has("images_every")) c.log_images_every = static_cast<int>(log.GetInt("images_every", 0, 1000000));
  }
  return c;
}

std::array<std::uint8_t, 32> LoadSigningKey(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw ConfigError(path + ": the signing key file does not exist");
  // What is not a regular file is refused before any advice about its mode:
  // "chmod 600 /dev/null" would harm the machine.
  if (!S_ISREG(st.st_mode)) {
    throw ConfigError(path + ": the signing key must be a regular file of 32 bytes (this is " +
                      (S_ISDIR(st.st_mode)    ? "a folder"
                       : S_ISCHR(st.st_mode)  ? "a character device"
                       : S_ISFIFO(st.st_mode) ? "a FIFO"
                                              : "not a regular file") +
                      "; make one with fpr-keys mavlink-key --out FILE)");
  }
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%03o", static_cast<unsigned>(st.st_mode & 0777));
    throw ConfigError(path + ": the signing key is readable by others (mode " + mode +
                      "); make it owner-only: chmod 600 " + path);
  }
  const std::string bytes = ReadRegularFile(path, 64, "signing key");
  if (bytes.size() != 32) {
    throw ConfigError(path + ": a signing key is 32 bytes, this file has " + std::to_string(bytes.size()) +
                      " (make one with: fpr-keys mavlink-key --out " + path + ")");
  }
  std::array<std::uint8_t, 32> key{};
  for (std::size_t k = 0; k < 32; ++k) key[k] = static_cast<std::uint8_t>(bytes[k]);
  return key;
}

}  // namespace fpr::io
