// Scenario files (fpr-scenario/1, docs/simulator.md): a file is read into
// the settings it states, relative paths resolve against its folder, the
// leg limits hold unless widened on purpose, and each kind of mistake is an
// error naming the file and the key. fpr-sim's own handling of a bad file
// (exit code, one line) is in tests/apps/fpr_sim_cli_test.cc.
#include "fpr/sim/scenario.h"

#include <gtest/gtest.h>

#include <fstream>

#include "../support/command.h"
#include "../support/random_robot.h"

namespace fpr::sim {
namespace {

std::string Write(const std::string& name, const std::string& body) {
  const std::string path = test::TempPath(name + ".yaml");
  std::ofstream(path) << "format: fpr-scenario/1\nname: " << name
                      << "\nrobot: " << test::SourcePath("data/robots/ls2n-fpr.yaml") << "\n"
                      << body;
  return path;
}

TEST(Scenario, AFileGivesTheSettingsItStates) {
  const Scenario s = LoadScenario(Write("good",
                                        "duration_s: 6\nmetrics_from_s: 1\n"
                                        "start: {position: [0, 0, 1.2], yaw_deg: 90}\n"
                                        "teleop:\n  - {from_s: 1, to_s: 2, v_H: [0.2, 0, 0], legs_deg: [40, 50, 60]}\n"
                                        "disturbances:\n  - {from_s: 2, to_s: 3, platform_force: [0, 0, -4]}\n"
                                        "controller_mode: decentralized\n"
                                        "simulator: {control_rate_hz: 100}\n"));
  EXPECT_EQ(s.name, "good");
  EXPECT_EQ(s.duration_s, 6);
  EXPECT_EQ(s.metrics_from_s, 1);
  EXPECT_NEAR(s.start_yaw, 90 * kDeg, 1e-15);
  ASSERT_EQ(s.teleop.size(), 1u);
  EXPECT_EQ(s.teleop[0].v_H.x(), 0.2);
  ASSERT_EQ(s.teleop[0].legs.size(), 3u);
  EXPECT_NEAR(s.teleop[0].legs[2], 60 * kDeg, 1e-15);
  ASSERT_EQ(s.disturbances.size(), 1u);
  EXPECT_EQ(s.disturbances[0].force_W.z(), -4);
  EXPECT_EQ(s.sim.mode, ControllerMode::kDecentralized);
  EXPECT_EQ(s.sim.control_rate_hz, 100);
  EXPECT_EQ(s.sim.controller.thrust_curve_factor, s.robot.thrust_model_factor);  // the robot file's
  // The operator's input in and outside its segment.
  EXPECT_EQ(TeleopAt(s, 1.5).v_H.x(), 0.2);
  EXPECT_EQ(TeleopAt(s, 2.5).v_H.x(), 0.0);
}

TEST(Scenario, LegsBeyondTheLimitsOnlyWhenWidenedOnPurpose) {
  const std::string legs = "duration_s: 3\nteleop:\n  - {from_s: 1, to_s: 2, legs_deg: [75, 50, 50]}\n";
  test::ExpectConfigError([&] { LoadScenario(Write("legs", legs)); }, "legs_deg");
  const Scenario wide = LoadScenario(Write("wide", legs + "beyond_leg_limits: true\n"));
  const model::RobotDescription shipped = model::LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  EXPECT_NEAR(wide.robot.leg_angle_max, shipped.leg_angle_max + 15 * kDeg, 1e-12);
}

TEST(Scenario, MistakesNameTheFileAndTheKey) {
  const auto fails = [](const std::string& name, const std::string& body, const std::string& needle) {
    const std::string path = Write(name, body);
    test::ExpectConfigError([&] { LoadScenario(path); }, needle);
    test::ExpectConfigError([&] { LoadScenario(path); }, name + ".yaml");
  };
  fails("typo", "duration_s: 3\nteleop:\n  - {from_s: 1, to_s: 2, vH: [0, 0, 1]}\n", "vH");
  fails("backwards", "duration_s: 3\nteleop:\n  - {from_s: 2, to_s: 1}\n", "to_s");
  fails("late", "duration_s: 3\ndisturbances:\n  - {from_s: 5, to_s: 6}\n", "from_s");
  fails("boards", "duration_s: 3\nboards:\n  - {center: [0, 0, 2]}\n", "tool");
  fails("success", "duration_s: 3\nsuccess: {final_error_m: 0.1}\n", "target");
  fails("mode", "duration_s: 3\ncontroller_mode: swarm\n", "controller_mode");
  fails("camera", "duration_s: 3\nestimation: {mode: vision, camera: no-such.yaml}\n", "no-such.yaml");
  const std::string no_robot = test::TempPath("norobot.yaml");
  std::ofstream(no_robot) << "format: fpr-scenario/1\nname: x\nrobot: missing.yaml\nduration_s: 1\n";
  test::ExpectConfigError([&] { LoadScenario(no_robot); }, "missing.yaml");
  // A name longer than the system takes (ENAMETOOLONG): "no such file", not
  // std::filesystem's exception (the scenario fuzz target's find).
  std::ofstream(no_robot) << "format: fpr-scenario/1\nname: x\nrobot: " << std::string(5000, 'r')
                          << ".yaml\nduration_s: 1\n";
  test::ExpectConfigError([&] { LoadScenario(no_robot); }, "no such file");
  const std::string old = test::TempPath("old.yaml");
  std::ofstream(old) << "format: fpr-scenario/0\nname: x\n";
  test::ExpectConfigError([&] { LoadScenario(old); }, "fpr-scenario/1");
}

}  // namespace
}  // namespace fpr::sim
