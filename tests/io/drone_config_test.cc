// The drone configuration (fpr-drone/1): the shipped files load, each fault
// is refused naming the file and the key, signing keys must be 32 bytes and
// owner-only, and the shipped nominal extrinsics are the simulator's mount.
#include "fpr/io/drone_config.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "../support/command.h"
#include "fpr/common/config.h"
#include "fpr/io/extrinsics.h"
#include "fpr/model/robot_description.h"
#include "fpr/synth/flight_sequence.h"

namespace fpr::io {
namespace {

namespace fs = std::filesystem;
const std::string kData = std::string(FPR_SOURCE_DIR) + "/data";

TEST(DroneConfig, TheShippedFilesLoad) {
  for (int i = 0; i < 3; ++i) {
    const DroneConfig c = LoadDroneConfig(kData + "/drones/sitl-drone" + std::to_string(i) + ".yaml");
    EXPECT_EQ(c.drone, i);
    EXPECT_EQ(c.camera_kind, DroneConfig::CameraKind::kDds);
    EXPECT_EQ(c.camera_location, "/fpr/drone" + std::to_string(i) + "/camera");
    EXPECT_EQ(c.autopilot_url, "udp://:" + std::to_string(14540 + i));
    EXPECT_EQ(c.autopilot_sysid, i + 1);
    EXPECT_TRUE(c.signing_key.empty());
    EXPECT_TRUE(fs::exists(c.robot)) << "paths resolved against the file's folder";
    EXPECT_TRUE(c.security_off) << "SITL on one machine says so";
  }
  // The Pi's template names the key set a lab makes next to it (data/keys):
  // a copy of the data folder with one.
  const std::string lab = test::FreshPath("drone_config_pi");
  fs::create_directories(lab);
  for (const char* d : {"drones", "robots", "cameras", "extrinsics", "filters"}) {
    if (fs::exists(kData + "/" + d)) fs::copy(kData + "/" + d, lab + "/" + d, fs::copy_options::recursive);
  }
  EXPECT_THROW(LoadDroneConfig(lab + "/drones/pi-drone0.yaml"), ConfigError) << "no key set made yet";
  fs::create_directories(lab + "/keys");
  const DroneConfig pi = LoadDroneConfig(lab + "/drones/pi-drone0.yaml");
  EXPECT_FALSE(pi.security_off);
  EXPECT_EQ(pi.security_keys, fs::path(lab + "/keys").lexically_normal().string());
  EXPECT_EQ(pi.camera_kind, DroneConfig::CameraKind::kGstreamer);
  EXPECT_EQ(pi.camera_location.rfind("libcamerasrc !", 0), 0u);
  EXPECT_EQ(pi.autopilot_url, "serial:///dev/ttyAMA0:921600");
  EXPECT_DOUBLE_EQ(pi.camera_latency_s, 0.03);
}

TEST(DroneConfig, TheNominalExtrinsicsAreTheSimulatorsMount) {
  const model::RobotDescription robot = model::LoadRobotDescription(kData + "/robots/ls2n-fpr.yaml");
  for (int i = 0; i < 3; ++i) {
    const Extrinsics file = LoadExtrinsics(kData + "/extrinsics/ls2n-nominal-drone" + std::to_string(i) + ".yaml");
    const Extrinsics sim = synth::FlightExtrinsics(robot, i);
    EXPECT_TRUE(file.X_BC.isApprox(sim.X_BC, 1e-12)) << i;
    EXPECT_TRUE(file.X_PM.isApprox(sim.X_PM, 1e-12)) << i;
  }
}

// A copy of sitl-drone0.yaml with `from` replaced by `to`, in a folder with
// the files it points to.
std::string Variant(const std::string& from, const std::string& to) {
  const std::string dir = test::FreshPath("drone_config");
  fs::create_directories(dir + "/drones");
  fs::copy(kData + "/robots", dir + "/robots");
  fs::copy(kData + "/cameras", dir + "/cameras");
  fs::copy(kData + "/extrinsics", dir + "/extrinsics");
  std::string text = test::ReadTextFile(kData + "/drones/sitl-drone0.yaml");
  const std::size_t k = text.find(from);
  EXPECT_NE(k, std::string::npos) << from;
  if (k != std::string::npos) text.replace(k, from.size(), to);
  std::ofstream(dir + "/drones/d.yaml") << text;
  return dir + "/drones/d.yaml";
}

TEST(DroneConfig, EachFaultIsNamed) {
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"format: fpr-drone/1", "format: fpr-drone/2", "expected 'fpr-drone/1'"},
      {"drone: 0 ", "drone: 40 ", "drone"},
      {"robot: ../robots/ls2n-fpr.yaml", "robot: ../robots/nope.yaml", "robot"},
      {"\"dds:/fpr/drone0/camera\"", "\"usb:/dev/video0\"", "expected dds:TOPIC, v4l2:DEVICE"},
      {"\"dds:/fpr/drone0/camera\"", "\"sequence:missing\"", "the sequence folder 'missing' does not exist"},
      {"\"dds:/fpr/drone0/camera\"", "\"v4l2:\"", "names no v4l2 location"},
      {"  rate_hz: 20", "  rate_hz: 0", "rate_hz"},
      {"network:", "netwrok:", "netwrok"},
      {"  domain: 0", "  domain: 300", "domain"},
      {"  sysid: 1", "  sysid: 0", "sysid"},
      {"signing_key: null", "signing_key: ../no-key", "signing_key"},
      // DDS Security is said, either way: no key means no flight.
      {"  security: off ", "  ", "network.security is missing"},
      {"  security: off ", "  security: ../no-keys ", "'../no-keys' does not exist"},
      {"  security: off ", "  security: ../robots/ls2n-fpr.yaml ", "is not a folder"},
  };
  for (const auto& [from, to, what] : cases) {
    const std::string path = Variant(from, to);
    try {
      LoadDroneConfig(path);
      ADD_FAILURE() << to << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("d.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << to << ": " << e.what();
    }
  }
}

TEST(SigningKey, ThirtyTwoBytesReadableByItsOwnerOnly) {
  const std::string path = test::TempPath("signing.key");
  {
    std::ofstream out(path, std::ios::binary);
    for (int k = 0; k < 32; ++k) out.put(static_cast<char>(k * 7));
  }
  ::chmod(path.c_str(), 0644);
  test::ExpectConfigError([&] { LoadSigningKey(path); }, "readable by others (mode 644)");
  ::chmod(path.c_str(), 0600);
  const std::array<std::uint8_t, 32> key = LoadSigningKey(path);
  EXPECT_EQ(key[3], 21);
  { std::ofstream(path, std::ios::app) << "x"; }
  test::ExpectConfigError([&] { LoadSigningKey(path); }, "a signing key is 32 bytes, this file has 33");
  test::ExpectConfigError([&] { LoadSigningKey(path + ".missing"); }, "does not exist");
}

}  // namespace
}  // namespace fpr::io
