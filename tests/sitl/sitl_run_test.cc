// The parts of fpr-sitl that are not I/O: the drone files refused before
// anything starts (each fault named with its file and key), the scenario's
// operator track as fpr-teleop's script, the vehicles' readings and the
// reported spreads.
#include "fpr/sitl/sitl_run.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../support/command.h"
#include "fpr/common/config.h"
#include "fpr/common/pose.h"
#include "fpr/io/camera_io.h"
#include "fpr/model/robot_model.h"

namespace fpr::sitl {
namespace {

const std::string kData = std::string(FPR_SOURCE_DIR) + "/data";

struct Fixture {
  sim::Scenario scenario = sim::LoadScenario(kData + "/scenarios/sitl-check.yaml");
  vision::CameraModel camera = io::LoadCameraInfoYaml(kData + "/cameras/rpi-v2-640x480.yaml");
  std::vector<io::DroneConfig> drones;
  Fixture() {
    for (int i = 0; i < 3; ++i) {
      drones.push_back(io::LoadDroneConfig(kData + "/drones/sitl-drone" + std::to_string(i) + ".yaml"));
    }
  }
};

TEST(SitlRun, TheShippedDroneFilesFlyTheShippedScenario) {
  Fixture f;
  EXPECT_NO_THROW(CheckDroneConfigs(f.drones, f.scenario, f.camera));
}

TEST(SitlRun, EachStaleOrWrongDroneFileIsRefusedNamingTheDroneAndTheKey) {
  const auto refused = [](const std::function<void(Fixture&)>& spoil, const std::string& needle) {
    Fixture f;
    spoil(f);
    test::ExpectConfigError([&] { CheckDroneConfigs(f.drones, f.scenario, f.camera); }, needle);
  };
  // Two files claiming one leg.
  refused([](Fixture& f) { f.drones[2].drone = 1; }, "sitl-drone2.yaml: drone 1, key 'drone': index 1 is already");
  // A leg out of order.
  refused([](Fixture& f) { std::swap(f.drones[0], f.drones[1]); }, "key 'drone': expected 0");
  // A robot file that is not the simulated one (a stale copy, here another file).
  refused([](Fixture& f) { f.drones[1].robot = kData + "/robots/square-4leg.yaml"; },
          "sitl-drone1.yaml: drone 1, key 'robot'");
  // A camera calibration that does not match the frames.
  refused([](Fixture& f) { f.camera.width = 1280; }, "key 'camera.calibration': ");
  refused([](Fixture& f) { f.camera.fx *= 1.01; }, "other intrinsics than the simulated camera's");
  // The camera elsewhere.
  refused([](Fixture& f) { f.drones[2].camera_location = "/fpr/drone0/camera"; },
          "sitl-drone2.yaml: drone 2, key 'camera.source': expected \"dds:/fpr/drone2/camera\"");
  refused([](Fixture& f) { f.drones[0].camera_kind = io::DroneConfig::CameraKind::kV4l2; }, "key 'camera.source'");
  // Two drones on one autopilot port, or a serial autopilot.
  refused([](Fixture& f) { f.drones[1].autopilot_url = f.drones[0].autopilot_url; },
          "key 'autopilot.url': port 14540 is already");
  refused([](Fixture& f) { f.drones[1].autopilot_url = "serial:///dev/ttyAMA0:921600"; }, "key 'autopilot.url'");
  // Drones that would not hear each other.
  refused([](Fixture& f) { f.drones[2].domain = 5; }, "key 'network.domain': 5 differs from drone 0's 0");
  // Too few files for the robot.
  refused([](Fixture& f) { f.drones.pop_back(); }, "has 3 legs but 2 drone configurations");
}

TEST(SitlRun, TheScriptIsTheScenariosTrackOnTeleopsClock) {
  Fixture f;
  Timeline tl;
  tl.arm_at_s = 6;
  tl.duration_s = f.scenario.duration_s;
  const std::string path = test::FreshPath("sitl_script.yaml");
  std::ofstream(path) << TeleopScript(f.scenario, tl);
  const ConfigNode root = ConfigNode::LoadFile(path);
  EXPECT_EQ(root.GetString("format"), "fpr-teleop-script/1");
  // The operator watches from the scenario's start, towards its track from its start.
  const ConfigNode watch = root.Child("watch");
  EXPECT_DOUBLE_EQ(watch.GetDouble("from_t"), tl.ScenarioStart());
  EXPECT_TRUE(watch.GetVector3("start").isApprox(f.scenario.start_position));
  EXPECT_DOUBLE_EQ(watch.GetDouble("gain"), f.scenario.op->gain);
  const ConfigNode steps = root.Child("steps");
  ASSERT_GE(steps.Size(), 5u);
  EXPECT_EQ(steps.At(0).GetString("action"), "arm");
  EXPECT_DOUBLE_EQ(steps.At(0).GetDouble("t"), 6.0);
  // Every step's input is TeleopAt's at its scenario time.
  for (std::size_t k = 1; k + 2 < steps.Size(); ++k) {
    const ConfigNode s = steps.At(k);
    const double t = s.GetDouble("t") - tl.ScenarioStart();
    const control::TeleopInput in = sim::TeleopAt(f.scenario, t);
    EXPECT_TRUE(s.GetVector3("v_H").isApprox(in.v_H, 1e-9) || (in.v_H.isZero() && s.GetVector3("v_H").isZero()))
        << "at " << t;
  }
  // The track's segment, 2 to 5 s, as the scenario has it.
  bool moving = false;
  for (std::size_t k = 0; k < steps.Size(); ++k) {
    if (steps.At(k).Has("v_H") && std::abs(steps.At(k).GetDouble("t") - (tl.ScenarioStart() + 2)) < 1e-9) {
      moving = steps.At(k).GetVector3("v_H").isApprox(Eigen::Vector3d(0.1, 0, 0.05));
    }
  }
  EXPECT_TRUE(moving);
  // Then the land at the scenario's end, and the end.
  EXPECT_EQ(steps.At(steps.Size() - 2).GetString("action"), "land");
  EXPECT_DOUBLE_EQ(steps.At(steps.Size() - 2).GetDouble("t"), tl.LandAt());
  EXPECT_EQ(steps.At(steps.Size() - 1).GetString("action"), "end");
}

TEST(SitlRun, AtRestTheAccelerometerReadsGravityUpInTheBody) {
  sim::QuadrotorSample q;
  // Tilted 30 degrees about x: gravity's reaction in B leans by as much.
  q.truth.X_WB.linear() = Eigen::AngleAxisd(0.5235987755982988, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const VehicleReading r = ReadingOf(q, Eigen::Vector3d::Zero(), 0.004);
  EXPECT_TRUE(r.f_B.isApprox(q.truth.X_WB.linear().transpose() * Eigen::Vector3d(0, 0, 9.81), 1e-6));
  EXPECT_NEAR(r.f_B.z(), 9.81 * std::cos(0.5235987755982988), 1e-3);
  // Accelerating up at 1 m/s^2: one more.
  q.truth.X_WB.linear().setIdentity();
  q.truth.v_WB_W = Eigen::Vector3d(0, 0, 0.004);
  EXPECT_NEAR(ReadingOf(q, Eigen::Vector3d::Zero(), 0.004).f_B.z(), 9.81 + 1.0, 1e-3);
}

TEST(SitlRun, TheAftermathSeesTheTouchdownItsSpeedAndACrash) {
  // The platform descends at 0.5 m/s from 1.0 m, its lowest quadrotor
  // 0.8 m below it, from a fault at 2 s on; it rests once the quadrotor is down.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(10), nu = Eigen::VectorXd::Zero(9);
  q(3) = 1;  // level
  Aftermath a(2.0);
  a.Add(1.0, q, nu, 5.0);  // before the fault: not counted
  for (int k = 0; k <= 200; ++k) {
    const double s = 2.0 + 0.01 * k;
    q(2) = std::max(0.81, 1.0 - 0.5 * (s - 2.0));
    nu(2) = q(2) > 0.81 ? -0.5 : 0.0;
    a.Add(s, q, nu, q(2) - 0.8);
  }
  const nlohmann::json j = a.Json();
  EXPECT_TRUE(j["landed"].get<bool>());
  EXPECT_NEAR(j["touchdown_s"].get<double>(), 2.0 + (1.0 - 0.85) / 0.5, 0.02) << "the quadrotor 5 cm above ground";
  EXPECT_NEAR(j["touchdown_speed_m_s"].get<double>(), 0.5, 1e-9);
  EXPECT_FALSE(j["crashed"].get<bool>()) << "0.5 m/s, level";
  EXPECT_NEAR(j["min_height_m"].get<double>(), 0.81, 1e-9);
  EXPECT_DOUBLE_EQ(j["from_s"].get<double>(), 2.0);
  // Tipped over 90 degrees: a crash, however it came down.
  q.segment<4>(3) << std::cos(M_PI / 4), std::sin(M_PI / 4), 0, 0;
  a.Add(4.5, q, nu, 0.0);
  EXPECT_TRUE(a.Json()["crashed"].get<bool>());
  EXPECT_NEAR(a.Json()["max_tilt_deg"].get<double>(), 90.0, 1e-6);
  // Too fast a touchdown is a crash too.
  Aftermath hard(0.0);
  q.segment<4>(3) << 1, 0, 0, 0;
  q(2) = 1.0;
  nu(2) = -2.0;
  hard.Add(0.0, q, nu, 0.5);
  hard.Add(0.1, q, nu, 0.0);
  EXPECT_TRUE(hard.Json()["crashed"].get<bool>());
}

TEST(SitlRun, SpreadsAreNearestRank) {
  std::vector<double> v;
  for (int k = 1; k <= 200; ++k) v.push_back(k);
  const Spread s = SpreadOf(v);
  EXPECT_EQ(s.n, 200);
  EXPECT_DOUBLE_EQ(s.p50, 100);
  EXPECT_DOUBLE_EQ(s.p99, 198);
  EXPECT_DOUBLE_EQ(s.max, 200);
  EXPECT_EQ(SpreadOf({}).n, 0);
}

}  // namespace
}  // namespace fpr::sitl
