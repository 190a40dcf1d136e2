// The programs as a careless or hostile user meets them, one suite per class
// of defect: no shell runs what a name holds; nothing is lost or left looking
// valid when a run fails, is interrupted, or meets a full or read-only disk.
// Programs are started by argument vector (io::ChildProcess), so that the
// names under test reach them byte for byte.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../support/command.h"
#include "fpr/io/process.h"

namespace {

namespace fs = std::filesystem;
using fpr::test::ReadTextFile;

struct Result {
  fpr::io::ExitStatus status;
  std::string out, err;
};

std::string Bin(const std::string& tool) { return std::string(FPR_BINARY_DIR) + "/bin/" + tool; }

// Runs a program of ours with `args`, its output captured; 300 s at most.
Result RunProgram(const std::string& tool, std::vector<std::string> args, const std::string& scratch) {
  args.insert(args.begin(), tool.front() == '/' ? tool : Bin(tool));
  const std::string out = scratch + ".out", err = scratch + ".err";
  Result r;
  r.status = fpr::io::RunProcess(args, {out, err}, 300.0);
  r.out = ReadTextFile(out);
  r.err = ReadTextFile(err);
  return r;
}

bool OneLine(const std::string& s) { return !s.empty() && s.find('\n') == s.size() - 1; }

// A short run of the simulator into `dir`.
Result Hover(const std::string& dir, const std::string& scratch, std::vector<std::string> more = {}) {
  std::vector<std::string> args = {"--scenario", "hover", "--duration", "3", "--quiet", "--out", dir};
  args.insert(args.end(), more.begin(), more.end());
  return RunProgram("fpr-sim", args, scratch);
}

bool RootWithMountNamespaces() {
  if (::geteuid() != 0) return false;
  return fpr::io::RunProcess({"unshare", "-m", "true"}, {"/dev/null", "/dev/null"}, 10.0).Ok();
}

// ---------------------------------------------------------------- no shell

TEST(NoShell, AFolderNamedWithShellSyntaxIsOnlyAName) {
  const std::string base = fpr::test::FreshPath("hostile_shell");
  const std::string run = base + "/x';touch " + base + "/PWNED;'$(touch " + base + "/PWNED2)";
  fs::create_directories(base);
  ASSERT_TRUE(Hover(run, base + "/sim").status.Ok());
  const Result r = RunProgram("fpr-report", {run}, base + "/report");  // with plots: the Python child
  EXPECT_TRUE(r.status.Ok()) << r.status.Describe() << ": " << r.err;
  EXPECT_FALSE(fs::exists(base + "/PWNED"));
  EXPECT_FALSE(fs::exists(base + "/PWNED2"));
  EXPECT_TRUE(fs::exists(run + "/report.md"));
  EXPECT_TRUE(fs::exists(run + "/force_z.png"));
}

// ------------------------------------------------------------ nothing lost

TEST(NothingLost, AFolderHoldingARunIsRefusedUnlessForced) {
  const std::string base = fpr::test::FreshPath("hostile_force");
  fs::create_directories(base);
  const std::string run = base + "/run";
  ASSERT_TRUE(Hover(run, base + "/a", {"--seed", "1"}).status.Ok());
  const std::string first = ReadTextFile(run + "/metrics.json");
  Result r = Hover(run, base + "/b", {"--seed", "2"});
  EXPECT_EQ(r.status.code, 2);
  EXPECT_TRUE(OneLine(r.err)) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(ReadTextFile(run + "/metrics.json"), first);
  r = Hover(run, base + "/c", {"--seed", "2", "--force"});
  ASSERT_TRUE(r.status.Ok()) << r.err;
  EXPECT_EQ(nlohmann::json::parse(ReadTextFile(run + "/metrics.json"))["seed"], 2);
}

TEST(NothingLost, AnInterruptedRunLeavesNothingThatLooksComplete) {
  const std::string base = fpr::test::FreshPath("hostile_sigint");
  fs::create_directories(base);
  const std::string run = base + "/run";
  fpr::io::ChildProcess sim = fpr::io::ChildProcess::Start(
      {Bin("fpr-sim"), "--scenario", "experiment1", "--quiet", "--out", run}, {base + "/out", base + "/err"});
  // Interrupted while it writes its logs.
  for (int k = 0; k < 600 && !fs::exists(run + "/log.csv.partial"); ++k) ::usleep(10000);
  ::usleep(500000);
  sim.Signal(SIGINT);
  const std::optional<fpr::io::ExitStatus> s = sim.Wait(30.0);
  ASSERT_TRUE(s);
  EXPECT_FALSE(s->Ok());
  EXPECT_FALSE(fs::exists(run + "/metrics.json"));
  EXPECT_FALSE(fs::exists(run + "/log.csv"));
  EXPECT_FALSE(fs::exists(run + "/quadrotors.csv"));
  EXPECT_TRUE(fs::exists(run + "/log.csv.partial"));
  // fpr-report does not take it for a run.
  const Result r = RunProgram("fpr-report", {run, "--no-plots"}, base + "/report");
  EXPECT_EQ(r.status.code, 2);
  EXPECT_NE(r.err.find("no metrics.json"), std::string::npos) << r.err;
}

TEST(NothingLost, AFailedReplayLeavesThePreviousEstimatesAndNoCompleteLookingFiles) {
  const std::string base = fpr::test::FreshPath("hostile_replay");
  fs::create_directories(base);
  const std::string seq = base + "/seq";
  ASSERT_TRUE(RunProgram("fpr-synth-sequence",
                         {"--out", seq, "--camera", std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml",
                          "--flight", "paper-like", "--robot",
                          std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml", "--duration", "1"},
                         base + "/synth")
                  .status.Ok());
  ASSERT_TRUE(RunProgram("fpr-replay", {"--sequence", seq, "--out", base + "/one"}, base + "/r1").status.Ok());
  const std::string estimates = ReadTextFile(base + "/one/estimates.csv");
  // Again into the same folder: refused, the first replay untouched.
  Result r = RunProgram("fpr-replay", {"--sequence", seq, "--out", base + "/one"}, base + "/r2");
  EXPECT_EQ(r.status.code, 2);
  EXPECT_EQ(ReadTextFile(base + "/one/estimates.csv"), estimates);
  // A frame that cannot be read half-way: the failed replay leaves no
  // estimates.csv or metrics.json.
  const std::string frame = seq + "/images/000010.png";
  ASSERT_TRUE(fs::exists(frame));
  std::ofstream(frame, std::ios::trunc) << "not a png";
  r = RunProgram("fpr-replay", {"--sequence", seq, "--out", base + "/two"}, base + "/r3");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("000010.png"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(base + "/two/estimates.csv"));
  EXPECT_FALSE(fs::exists(base + "/two/metrics.json"));
}

// In a private mount namespace: a tiny tmpfs that fills up, then read-only.
TEST(NothingLost, AFullOrReadOnlyDiskIsAnErrorAndLeavesNoCompleteLookingFiles) {
  if (!RootWithMountNamespaces()) GTEST_SKIP() << "needs root and unshare -m (mount namespaces)";
  const std::string base = fpr::test::FreshPath("hostile_disk");
  fs::create_directories(base + "/mnt");
  const std::string mnt = base + "/mnt";
  // 64 KiB: log.csv of a 3 s hover needs about 1 MB.
  const std::string script = "mount -t tmpfs -o size=64k tmpfs '" + mnt + "' || exit 99; '" + Bin("fpr-sim") +
                             "' --scenario hover --duration 3 --quiet --out '" + mnt + "/run'; echo \"exit=$?\"; ls '" +
                             mnt + "/run'";
  Result r = RunProgram("/usr/bin/unshare", {"-m", "sh", "-c", script}, base + "/full");
  ASSERT_NE(r.status.code, 99) << r.err;
  EXPECT_NE(r.out.find("exit=2"), std::string::npos) << r.out << r.err;
  EXPECT_NE(r.err.find("No space left"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("metrics.json"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("log.csv\n"), std::string::npos) << r.out;
  // A run folder on a read-only file system: fpr-report says it cannot
  // write report.md, and does not claim it did.
  const std::string run = base + "/good";
  ASSERT_TRUE(Hover(run, base + "/sim").status.Ok());
  const std::string ro = "mount -t tmpfs tmpfs '" + mnt + "' && cp -r '" + run + "' '" + mnt +
                         "/run' && mount -o remount,ro '" + mnt + "' || exit 99; '" + Bin("fpr-report") + "' '" + mnt +
                         "/run' --no-plots; echo \"exit=$?\"";
  r = RunProgram("/usr/bin/unshare", {"-m", "sh", "-c", ro}, base + "/ro");
  ASSERT_NE(r.status.code, 99) << r.err;
  EXPECT_NE(r.out.find("exit=2"), std::string::npos) << r.out << r.err;
  EXPECT_NE(r.err.find("report.md: cannot write"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("report.md"), std::string::npos) << r.out;
}

TEST(NothingLost, OneBadRunInAFolderOfRunsIsListedAndTheOthersReported) {
  const std::string base = fpr::test::FreshPath("hostile_batch");
  ASSERT_TRUE(Hover(base + "/a", base + "_a").status.Ok());
  ASSERT_TRUE(Hover(base + "/b", base + "_b").status.Ok());
  fs::create_directories(base + "/c");
  std::ofstream(base + "/c/metrics.json") << "{\"scenario\": 3, \"roll_rmse_deg\": \"x\"}";
  const Result r = RunProgram("fpr-report", {base, "--no-plots"}, base + "_report");
  EXPECT_EQ(r.status.code, 1);  // partial
  EXPECT_NE(r.err.find(base + "/c/metrics.json: a value of the wrong kind"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(base + "/a/report.md"));
  EXPECT_TRUE(fs::exists(base + "/b/report.md"));
  const std::string summary = ReadTextFile(base + "/summary.md");
  EXPECT_NE(summary.find("| a | hover |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("| b | hover |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("## Not reported\n\n- c: "), std::string::npos) << summary;
}

}  // namespace
