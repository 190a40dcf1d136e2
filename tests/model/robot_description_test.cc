#include "fpr/model/robot_description.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "../support/command.h"
#include "../support/random_robot.h"

namespace fpr::model {
namespace {

// The shipped prototype file with one substitution applied; fails the test if
// `from` is not in the file (so a stale test cannot pass silently).
std::string Prototype(const std::string& from = "", const std::string& to = "") {
  std::string text = test::ReadTextFile(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  if (!from.empty()) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << "'" << from << "' not in ls2n-fpr.yaml";
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  return text;
}

void ExpectRejected(const std::string& text, std::initializer_list<std::string> parts) {
  try {
    RobotDescriptionFromYaml(text, "robot.yaml");
    ADD_FAILURE() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message must be one line: " << msg;
    for (const std::string& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

TEST(RobotDescription, PrototypeHasThePaperValues) {
  const RobotDescription d = LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  EXPECT_EQ(d.num_legs(), 3);
  EXPECT_DOUBLE_EQ(d.leg_length, 1.043);
  EXPECT_DOUBLE_EQ(d.leg_mass, 0.066);
  EXPECT_DOUBLE_EQ(d.leg_com_distance, 0.599);
  EXPECT_DOUBLE_EQ(d.platform_mass, 0.25);
  EXPECT_DOUBLE_EQ(d.leg_inertia_L(1, 1), 0.035);
  EXPECT_DOUBLE_EQ(d.platform_inertia_P(2, 2), 1e-3);
  EXPECT_EQ(d.marker.family, "aruco:ARUCO_MIP_36h12");
  EXPECT_DOUBLE_EQ(d.marker.size, 0.109);
  EXPECT_NEAR(d.leg_angle_min, 35.0 * std::numbers::pi / 180, 1e-15);
  EXPECT_NEAR(d.leg_angle_max, 65.0 * std::numbers::pi / 180, 1e-15);
  for (int i = 0; i < 3; ++i) {
    const JointDescription& j = d.joints[static_cast<std::size_t>(i)];
    EXPECT_NEAR(j.p_PA.norm(), 0.117, 1e-12);
    // Axis tangent to the circle, z_P x r_i, and the zero direction is r_i.
    const Eigen::Vector3d r = j.p_PA.normalized();
    EXPECT_LT((j.axis_P - Eigen::Vector3d::UnitZ().cross(r)).norm(), 1e-12);
    EXPECT_LT((LegZeroDirection(j) - r).norm(), 1e-12);
  }
  // Marker faces down.
  EXPECT_LT((d.marker.X_PM.linear().col(2) + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(RobotDescription, FourLegExampleDefaultsTheAxisToTheTangent) {
  const RobotDescription d = LoadRobotDescription(test::SourcePath("data/robots/square-4leg.yaml"));
  ASSERT_EQ(d.num_legs(), 4);
  EXPECT_LT((d.joints[1].axis_P - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(d.quadrotor_mass[2], 1.25);
}

TEST(RobotDescription, BadFilesNameTheProblem) {
  ExpectRejected(Prototype("  length: 1.043", ""), {"robot.yaml", "missing required key 'length'", "'leg'"});
  ExpectRejected(
      Prototype("  - {p_PA: [-0.0585, -0.10132497224277932, 0.0], axis_P: [0.8660254037844386, -0.5, 0.0]}\n", ""),
      {"'joints'", "at least 3 legs, got 2"});
  ExpectRejected(Prototype("mass: 0.066", "mass: -0.066"), {"'leg.mass'", "-0.066", "> 0"});
  ExpectRejected(Prototype("axis_P: [0.0, 1.0, 0.0]", "axis_P: [0.0, 0.0, 0.0]"), {"'joints[0].axis_P'", "non-zero"});
  ExpectRejected(Prototype("axis_P: [0.0, 1.0, 0.0]", "axis_P: [0.0, 0.0, 1.0]"), {"'joints[0]'", "parallel"});
  ExpectRejected(Prototype("length: 1.043", "length: one"), {"robot.yaml:", "'leg.length'", "'one' is not a finite"});
  ExpectRejected("", {"robot.yaml", "empty"});
  ExpectRejected("# only a comment\n", {"robot.yaml", "empty"});
  ExpectRejected(Prototype("platform:", "platfrom:"), {"unknown key 'platfrom'"});
  ExpectRejected(Prototype("format: fpr-robot/1", "format: fpr-robot/9"), {"'format'", "fpr-robot/1"});
  ExpectRejected(Prototype("[35, 65]", "[65, 35]"), {"'leg_angle_limits_deg'", "min < max"});
  ExpectRejected(Prototype("[35, 65]", "[35, 190]"), {"'leg_angle_limits_deg[1]'", "(0, 180)"});
  ExpectRejected(Prototype("inertia: [1.0e-5, 0.035, 0.035]", "inertia: [1.0e-5, 0.035, 0.1]"),
                 {"'leg.inertia'", "triangle"});
  ExpectRejected(Prototype("inertia: [1.0e-5, 0.035, 0.035]", "inertia: [0.0, 0.035, 0.035]"),
                 {"'leg.inertia'", "positive definite"});
  ExpectRejected(Prototype("com_distance: 0.599", "com_distance: 2.0"), {"'leg.com_distance'", "[0, 1.043]"});
  ExpectRejected(Prototype("mass: 1.2 ", "mass: [1.2, 1.2] "), {"'quadrotors.mass'", "3 values"});
  ExpectRejected(Prototype("thrust_max: 26.0", "thrust_max: 0.1"), {"'quadrotors.thrust_max'", "> 0.5"});
  ExpectRejected(Prototype("q: [0.0, 1.0, 0.0, 0.0]", "q: [0.0, 2.0, 0.0, 0.0]"), {"'marker.X_PM.q'", "unit norm"});
  ExpectRejected("format: fpr-robot/1\nname: x\njoints: [1, 2\n", {"robot.yaml:", "not valid YAML"});
}

TEST(RobotDescription, MissingFileIsReported) {
  EXPECT_THROW(LoadRobotDescription("/no/such/robot.yaml"), ConfigError);
}

TEST(RobotDescription, TotalMassSumsEveryBody) {
  const RobotDescription d = LoadRobotDescription(test::SourcePath("data/robots/ls2n-fpr.yaml"));
  EXPECT_NEAR(d.TotalMass(), 0.25 + 3 * 0.066 + 3 * 1.2, 1e-12);
}

}  // namespace
}  // namespace fpr::model
