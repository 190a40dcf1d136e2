// fpr-report on fpr-sim output: the tables (shaped like the paper's Tables
// 2-4, numbers from metrics.json), the PNG plots through /usr/bin/python3 and
// matplotlib, the summary of a folder of runs, and clear errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../support/command.h"

namespace {

using fpr::test::CommandResult;
using fpr::test::ReadTextFile;
using fpr::test::RunTool;
using fpr::test::TempPath;

bool IsPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in && std::string(magic + 1, 3) == "PNG";
}

std::string Fixed2(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

TEST(FprReportCli, TablesAndPlotsOfAVisionRunAndASummaryOfRuns) {
  const std::string runs = fpr::test::FreshPath("report_runs");
  for (const char* seed : {"1", "2"}) {
    const CommandResult r = RunTool("fpr-sim", std::string("--scenario hover --duration 3 --controller decentralized "
                                                           "--estimation vision --quiet --seed ") +
                                                   seed + " --out " + runs + "/hover-" + seed);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const CommandResult r = RunTool("fpr-report", runs);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string run = runs + "/hover-1";
  const std::string report = ReadTextFile(run + "/report.md");
  for (const char* heading : {"cf. Table 2", "cf. Table 3", "cf. Table 4"}) {
    EXPECT_NE(report.find(heading), std::string::npos) << heading;
  }
  // The numbers are metrics.json's.
  const nlohmann::json m = nlohmann::json::parse(ReadTextFile(run + "/metrics.json"));
  EXPECT_NE(
      report.find("| " + Fixed2(m["roll_rmse_deg"].get<double>()) + " | " + Fixed2(m["pitch_rmse_deg"].get<double>()) +
                  " | " + Fixed2(m["leg_angle_rmse_deg"].get<double>())),
      std::string::npos)
      << report;
  const nlohmann::json& raw = m["drones"][1]["relative_pose_raw"];
  EXPECT_NE(report.find("| 1 | raw | " + Fixed2(100 * raw["x_rmse_m"].get<double>()) + " | "), std::string::npos)
      << report;
  for (const char* png : {"relative_pose.png", "force_z.png", "attitude.png"}) {
    EXPECT_TRUE(IsPng(run + "/" + png)) << png;
  }
  EXPECT_FALSE(std::filesystem::exists(run + "/contact_force.png"));  // no contact in this run
  const std::string summary = ReadTextFile(runs + "/summary.md");
  EXPECT_NE(summary.find("| hover-1 | hover | decentralized | vision | 1 |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("| hover-2 | hover | decentralized | vision | 2 |"), std::string::npos) << summary;
}

TEST(FprReportCli, BadFoldersAreClearErrors) {
  const auto fails = [](const std::string& dir, const std::string& needle) {
    const CommandResult r = RunTool("fpr-report", dir + " --no-plots");
    EXPECT_EQ(r.exit_code, 2) << dir;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  };
  fails(TempPath("report_no_such_folder"), "no such folder");
  const std::string empty = TempPath("report_empty");
  std::filesystem::create_directories(empty);
  fails(empty, "no metrics.json");
  const std::string broken = TempPath("report_broken");
  std::filesystem::create_directories(broken);
  std::ofstream(broken + "/metrics.json") << "{\"roll_rmse_deg\": ";
  fails(broken, "metrics.json: not JSON");
}

}  // namespace
