// fpr-model as a user runs it: exit codes, one-line reasons, and the JSON contract.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../support/command.h"
#include "../support/random_robot.h"
#include "fpr/model/robot_model.h"

namespace {

using fpr::test::CommandResult;
using fpr::test::ReadTextFile;

CommandResult RunModel(const std::string& args) { return fpr::test::RunTool("fpr-model", args); }

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = fpr::test::TempPath(name);
  std::ofstream(path) << text;
  return path;
}

std::string Prototype() { return fpr::test::SourcePath("data/robots/ls2n-fpr.yaml"); }

void ExpectOneLineFailure(const CommandResult& r, const std::string& must_contain) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err.rfind("fpr-model: ", 0), 0u) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line expected: " << r.err;
  EXPECT_NE(r.err.find(must_contain), std::string::npos) << r.err;
}

TEST(FprModelCli, SummaryOfThePrototype) {
  const CommandResult r = RunModel("--robot " + Prototype());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("total mass            4.0480 kg"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("leg-angle limits      [35.0, 65.0] deg"), std::string::npos);
  EXPECT_NE(r.out.find("leg 3  50.0 deg  inside the limits"), std::string::npos);
  EXPECT_NE(r.out.find("singularity margin at nominal"), std::string::npos);
  EXPECT_NE(r.out.find("nominal configuration is feasible"), std::string::npos);
}

TEST(FprModelCli, ReportsANominalConfigurationOutsideTheLimits) {
  std::string text = ReadTextFile(Prototype());
  text.replace(text.find("nominal_leg_angles_deg: 50"), 26, "nominal_leg_angles_deg: [50, 70, 50]");
  const CommandResult r = RunModel("--robot " + WriteTemp("outside.yaml", text));
  ASSERT_EQ(r.exit_code, 1) << "a checker that finds a problem exits non-zero: " << r.err;
  EXPECT_NE(r.out.find("leg 2  70.0 deg  OUTSIDE the limits"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("NOT feasible"), std::string::npos);
}

TEST(FprModelCli, JsonAtAGivenStateMatchesTheLibrary) {
  const std::string q = "0.1,-0.2,1.5,0.9,0.1,-0.2,0.3,0.8,0.9,1.0";
  const std::string nu = "0.3,-0.1,0.2,0.5,-0.4,0.1,0.2,-0.3,0.1";
  const CommandResult r = RunModel("--robot " + Prototype() + " --q " + q + " --nu " + nu + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"n", "joints", "leg_length", "leg_com_distance", "mass_platform", "inertia_platform",
                          "mass_leg", "inertia_leg", "mass_quadrotor", "p_WB", "J", "M", "c", "g"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["n"], 3);
  EXPECT_EQ(j["joints"].size(), 3u);
  EXPECT_EQ(j["joints"][0]["p_PA"].size(), 3u);
  EXPECT_EQ(j["J"].size(), 9u);
  EXPECT_EQ(j["J"][0].size(), 9u);
  EXPECT_EQ(j["inertia_leg"].size(), 3u);

  // Same numbers as the library at the same (normalized) state.
  const fpr::model::RobotModel model(fpr::model::LoadRobotDescription(Prototype()));
  fpr::model::ModelWorkspace ws(model);
  Eigen::VectorXd qv(10), nuv(9);
  qv << 0.1, -0.2, 1.5, 0.9, 0.1, -0.2, 0.3, 0.8, 0.9, 1.0;
  qv.segment<4>(3).normalize();
  nuv << 0.3, -0.1, 0.2, 0.5, -0.4, 0.1, 0.2, -0.3, 0.1;
  model.ComputeKinematics(qv, ws);
  model.ComputeDynamics(qv, nuv, ws);
  const Eigen::VectorXd c = ws.C * nuv;
  for (int r_ = 0; r_ < 9; ++r_) {
    for (int k = 0; k < 9; ++k) {
      EXPECT_NEAR(j["J"][r_][k].get<double>(), ws.J(r_, k), 1e-15);
      EXPECT_NEAR(j["M"][r_][k].get<double>(), ws.M(r_, k), 1e-15);
    }
    EXPECT_NEAR(j["c"][r_].get<double>(), c(r_), 1e-14);
    EXPECT_NEAR(j["g"][r_].get<double>(), ws.g(r_), 1e-14);
  }
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(j["p_WB"][i][k].get<double>(), ws.p_WB(3 * i + k), 1e-15);
  }
}

TEST(FprModelCli, BadRobotFilesGiveOneLineReasons) {
  const std::string proto = ReadTextFile(Prototype());
  auto variant = [&](const std::string& from, const std::string& to) {
    std::string t = proto;
    const std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    return t;
  };
  ExpectOneLineFailure(RunModel("--robot " + WriteTemp("empty.yaml", "")), "empty");
  ExpectOneLineFailure(RunModel("--robot /no/such/file.yaml"), "cannot open");
  ExpectOneLineFailure(RunModel("--robot " + WriteTemp("neg.yaml", variant("mass: 0.066", "mass: -1"))), "leg.mass");
  ExpectOneLineFailure(RunModel("--robot " + WriteTemp("nan.yaml", variant("length: 1.043", "length: abc"))),
                       "leg.length");
  ExpectOneLineFailure(RunModel("--robot " + WriteTemp("miss.yaml", variant("  com_distance: 0.599", ""))),
                       "com_distance");
}

TEST(FprModelCli, BadStateArgumentsGiveOneLineReasons) {
  ExpectOneLineFailure(RunModel("--robot " + Prototype() + " --json --q 1,2,3"), "expected 10");
  ExpectOneLineFailure(RunModel("--robot " + Prototype() + " --json --q 0,0,1,1,0,0,0,0.8,x,0.8"), "'x'");
  ExpectOneLineFailure(RunModel("--robot " + Prototype() + " --json --q 0,0,1,0,0,0,0,0.8,0.8,0.8"), "quaternion");
  ExpectOneLineFailure(RunModel("--robot " + Prototype() + " --json --nu 1,2"), "expected 9");
  ExpectOneLineFailure(RunModel("--robot " + Prototype() + " --q 0,0,1,1,0,0,0,0.8,0.8,0.8"), "--json");
}

TEST(FprModelCli, HelpAndMissingOptions) {
  const CommandResult help = RunModel("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--robot"), std::string::npos);
  const CommandResult missing = RunModel("");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("--robot"), std::string::npos) << missing.err;
}

}  // namespace
