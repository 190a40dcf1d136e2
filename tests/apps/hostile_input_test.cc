// The programs as a careless or hostile user meets them, one suite per class
// of defect: no shell runs what a name holds; nothing is lost or left looking
// valid when a run fails, is interrupted, or meets a full or read-only disk.
// Programs are started by argument vector (io::ChildProcess), so that the
// names under test reach them byte for byte.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "../support/command.h"
#include "fpr/comms/dds.h"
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
  for (int k = 0; k < 6000 && !fs::exists(run + "/log.csv.partial"); ++k)
    ::usleep(10000);  // up to 60 s on a slow machine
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

// A 69-byte PNG whose header declares 65535 x 65535 pixels (4 GB decoded).
void HugePng(const std::string& path) {
  std::string b = "\x89PNG\r\n\x1a\n" + std::string("\0\0\0\x0d", 4) + "IHDR" +
                  std::string("\0\0\xff\xff\0\0\xff\xff", 8) + std::string("\x08\0\0\0\0", 5);
  b += std::string(69 - b.size(), '\0');
  std::ofstream(path, std::ios::binary | std::ios::trunc) << b;
}

// A short synthetic flight to replay, made once per test.
std::string Flight(const std::string& base) {
  const std::string seq = base + "/seq";
  const Result r = RunProgram(
      "fpr-synth-sequence",
      {"--out", seq, "--camera", std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml", "--flight",
       "paper-like", "--robot", std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml", "--duration", "1"},
      base + "/synth");
  EXPECT_TRUE(r.status.Ok()) << r.err;
  return seq;
}

TEST(NothingLost, AReplayIntoAFolderHoldingOneIsRefusedAndTheFirstKept) {
  const std::string base = fpr::test::FreshPath("hostile_replay");
  fs::create_directories(base);
  const std::string seq = Flight(base);
  ASSERT_TRUE(RunProgram("fpr-replay", {"--sequence", seq, "--out", base + "/one"}, base + "/r1").status.Ok());
  const std::string estimates = ReadTextFile(base + "/one/estimates.csv");
  const Result r = RunProgram("fpr-replay", {"--sequence", seq, "--out", base + "/one"}, base + "/r2");
  EXPECT_EQ(r.status.code, 2);
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(ReadTextFile(base + "/one/estimates.csv"), estimates);
}

// ------------------------------------------------- nothing silently wrong

// Rewrites a CSV keeping its header; `edit` maps the data rows.
void EditRows(const std::string& path, const std::function<std::vector<std::string>(std::vector<std::string>)>& edit) {
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  in.close();
  std::ofstream out(path, std::ios::trunc);
  out << header << "\n";
  for (const std::string& r : edit(rows)) out << r << "\n";
}

// imu.csv through EditRows, row by row: `edit(k, line)` (k from 1) returns
// the new line ending in a newline, or nothing to drop it.
void EditImu(const std::string& seq, const std::function<std::string(int, const std::string&)>& edit) {
  EditRows(seq + "/imu.csv", [&](std::vector<std::string> rows) {
    std::vector<std::string> out;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const std::string r = edit(static_cast<int>(k) + 1, rows[k]);
      if (!r.empty()) out.push_back(r.substr(0, r.size() - 1));
    }
    return out;
  });
}

TEST(NothingSilentlyWrong, ReplayRefusesAnImuItCannotUse) {
  const std::string base = fpr::test::FreshPath("hostile_imu");
  fs::create_directories(base);
  const std::string seq = Flight(base);
  const std::string saved = ReadTextFile(seq + "/imu.csv");
  const auto expect_refused = [&](const std::string& what, const std::string& needle) {
    const Result r = RunProgram("fpr-replay", {"--sequence", seq, "--out", base + "/" + what}, base + "/" + what);
    EXPECT_EQ(r.status.code, 2) << what << ": " << r.out;
    EXPECT_TRUE(OneLine(r.err)) << what << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << what << ": " << r.err;
    EXPECT_FALSE(fs::exists(base + "/" + what + "/metrics.json")) << what;
    std::ofstream(seq + "/imu.csv", std::ios::trunc) << saved;
  };
  EditImu(seq, [](int k, const std::string& l) { return k == 1 ? l + "\n" : std::string(); });
  expect_refused("one_row", "has 1 sample");
  EditImu(seq, [](int, const std::string& l) {
    // Every gyro field non-finite (t_ns, then wx, wy, wz).
    std::string out = l.substr(0, l.find(','));
    std::size_t pos = l.find(',');
    for (int f = 0; pos != std::string::npos; ++f) {
      const std::size_t next = l.find(',', pos + 1);
      out += "," + (f < 3 ? std::string("nan") : l.substr(pos + 1, next == std::string::npos ? next : next - pos - 1));
      pos = next;
    }
    return out + "\n";
  });
  expect_refused("all_nan", "are not finite numbers");
  EditImu(seq, [](int, const std::string& l) {  // 100 s after the images
    const long long t = std::stoll(l.substr(0, l.find(','))) + 100'000'000'000LL;
    return std::to_string(t) + l.substr(l.find(',')) + "\n";
  });
  expect_refused("late", "do not overlap");
  EditImu(seq, [](int k, const std::string& l) {  // the last row near the end of time
    if (k < 200) return l + "\n";
    return k == 200 ? "9223372036854775000" + l.substr(l.find(',')) + "\n" : std::string();
  });
  expect_refused("end_of_time", "the gyro must not stop");
}

TEST(NothingSilentlyWrong, ReplaySkipsAndCountsFramesNotTheCamerasSize) {
  const std::string base = fpr::test::FreshPath("hostile_frames");
  fs::create_directories(base);
  const std::string seq = Flight(base);
  // One frame at half size, one unreadable, one that declares 65535 x 65535.
  {
    std::ofstream(seq + "/images/000007.png", std::ios::trunc) << "not a png";
    const std::string src = seq + "/images/000003.png";
    ASSERT_TRUE(RunProgram("/usr/bin/python3",
                           {"-c",
                            "import sys; d=open(sys.argv[1],'rb').read(); open(sys.argv[1],'wb').write(d[:16]+"
                            "(320).to_bytes(4,'big')+(240).to_bytes(4,'big')+d[24:])",
                            src},
                           base + "/py")
                    .status.Ok());
  }
  HugePng(seq + "/images/000011.png");
  Result r = RunProgram("fpr-replay", {"--sequence", seq, "--out", base + "/run"}, base + "/r");
  EXPECT_EQ(r.status.code, 1) << r.err;  // done, with frames skipped
  for (const char* f : {"000003.png: the image is 320x240, the camera 640x480", "000007.png: cannot read",
                        "000011.png: the image declares 65535x65535"}) {
    EXPECT_NE(r.err.find(f), std::string::npos) << f << "\n" << r.err;
  }
  EXPECT_EQ(nlohmann::json::parse(ReadTextFile(base + "/run/metrics.json"))["bad_frames"], 3);
  // A camera.yaml of another size than the images: every frame skipped,
  // refused. (One of 8 x 8 is refused when read: its principal point is
  // outside it.)
  std::string cam = ReadTextFile(seq + "/camera.yaml");
  cam.replace(cam.find("image_width: 640"), 16, "image_width: 1280");
  cam.replace(cam.find("image_height: 480"), 17, "image_height: 960");
  std::ofstream(seq + "/camera.yaml", std::ios::trunc) << cam;
  r = RunProgram("fpr-replay", {"--sequence", seq, "--out", base + "/run8"}, base + "/r8");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("20 of 20 frames skipped"), std::string::npos) << r.err;
}

// --------------------------------------------- numbers and useless options

TEST(BadOptions, NumbersMustBeFiniteAndInRangeAndLongRunsAreAskedFor) {
  const std::string base = fpr::test::FreshPath("hostile_numbers");
  fs::create_directories(base);
  const auto refused = [&](const std::string& tool, const std::vector<std::string>& args, const std::string& needle) {
    const Result r = RunProgram(tool, args, base + "/x");
    EXPECT_EQ(r.status.code, 2) << tool << " " << args.back() << ": " << r.out;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_LT(r.err.size(), 200u) << r.err;  // no 309-digit DBL_MAX
  };
  const std::string out = base + "/run";
  refused("fpr-sim", {"--scenario", "hover", "--out", out, "--duration", "nan"}, "--duration: 'nan' is not a finite");
  refused("fpr-sim", {"--scenario", "hover", "--out", out, "--duration", "-1"}, "'-1' is not > 0");
  refused("fpr-sim", {"--scenario", "hover", "--out", out, "--duration", "1e9"}, "--allow-long");
  refused("fpr-detect", {"--camera", "c.yaml", "--marker", "tag36h11", "--size", "nan", "x.png"},
          "--size: 'nan' is not a finite");
  refused("fpr-detect", {"--camera", "c.yaml", "--marker", "tag36h11", "--size", "0.1", "--id", "-1", "x.png"},
          "--id: '-1' is not >= 0");
  refused("fpr-synth-sequence",
          {"--out", out, "--camera", "c.yaml", "--flight", "paper-like", "--duration", "1e9", "--robot", "r.yaml"},
          "--allow-long");
  EXPECT_FALSE(fs::exists(out));
}

TEST(BadOptions, OptionsThatWouldDoNothingAreRefused) {
  const std::string base = fpr::test::FreshPath("hostile_useless");
  fs::create_directories(base);
  const std::string cam = std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml";
  Result r =
      RunProgram("fpr-sim", {"--scenario", "hover", "--out", base + "/a", "--camera", "rpi-v2-640x480"}, base + "/a");
  EXPECT_EQ(r.status.code, 2);
  EXPECT_NE(r.err.find("--camera does nothing without --estimation vision"), std::string::npos) << r.err;
  std::ofstream(base + "/faults.yaml") << "format: fpr-faults/1\nframe_drop: 0.2\n";
  r = RunProgram("fpr-sim", {"--scenario", "hover", "--out", base + "/b", "--faults", base + "/faults.yaml"},
                 base + "/b");
  EXPECT_EQ(r.status.code, 2);
  EXPECT_NE(r.err.find("camera faults"), std::string::npos) << r.err;
  r = RunProgram("fpr-synth-sequence", {"--out", base + "/c", "--camera", cam, "--false-fraction", "0.1"}, base + "/c");
  EXPECT_EQ(r.status.code, 2);
  EXPECT_NE(r.err.find("--false-fraction is for --flight sequences only"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(base + "/c"));
}

TEST(BadOptions, AKeyGivenTwiceInAScenarioIsRefused) {
  const std::string base = fpr::test::FreshPath("hostile_dupkey");
  fs::create_directories(base);
  std::string sc = ReadTextFile(std::string(FPR_SOURCE_DIR) + "/data/scenarios/hover.yaml");
  sc.replace(sc.find("robot: ../robots/"), 17, "robot: " + std::string(FPR_SOURCE_DIR) + "/data/robots/");
  sc += "duration_s: 5\n";
  std::ofstream(base + "/s.yaml") << sc;
  const Result r = RunProgram("fpr-sim", {"--scenario", base + "/s.yaml", "--out", base + "/run"}, base + "/r");
  EXPECT_EQ(r.status.code, 2);
  EXPECT_NE(r.err.find("'duration_s' given twice (first at line"), std::string::npos) << r.err;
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
  std::ofstream(base + "/c/metrics.json") << "{\"scenario\": 3, \"duration_s\": 3, \"roll_rmse_deg\": \"x\"}";
  fs::create_directories(base + "/d");
  std::ofstream(base + "/d/metrics.json") << "{}";  // was reported as a run of nothing
  const Result r = RunProgram("fpr-report", {base, "--no-plots"}, base + "_report");
  EXPECT_EQ(r.status.code, 1);  // partial
  // The first wrong key in the object's (sorted) order is named.
  EXPECT_NE(r.err.find(base + "/c/metrics.json: key '/roll_rmse_deg' must be a number, not string (\"x\")"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find(base + "/d/metrics.json: no key 'scenario': not a run of fpr-sim or fpr-sitl"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(base + "/d/report.md"));
  EXPECT_TRUE(fs::exists(base + "/a/report.md"));
  EXPECT_TRUE(fs::exists(base + "/b/report.md"));
  const std::string summary = ReadTextFile(base + "/summary.md");
  EXPECT_NE(summary.find("| a | hover |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("| b | hover |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("## Not reported\n\n- c: "), std::string::npos) << summary;
  EXPECT_NE(summary.find("\n- d: "), std::string::npos) << summary;
}

// ------------------------------------------- no nonsense result called good

TEST(NoNonsenseResult, HandEyeRefusesANanAZeroCovarianceOrResidualsItsNoiseCannotExplain) {
  const std::string base = fpr::test::FreshPath("hostile_handeye");
  fs::create_directories(base);
  const std::string ds = base + "/ds";
  ASSERT_TRUE(RunProgram("fpr-calibrate", {"synth", "handeye", "--views", "40", "--out", ds}, base + "/s").status.Ok());
  const std::string mocap = ReadTextFile(ds + "/mocap.csv");
  const auto refused = [&](const std::string& what, std::vector<std::string> more, const std::string& needle) {
    std::vector<std::string> args = {"handeye", "--quiet", "--dataset", ds, "--out", base + "/" + what + ".yaml"};
    args.insert(args.end(), more.begin(), more.end());
    const Result r = RunProgram("fpr-calibrate", args, base + "/" + what);
    EXPECT_EQ(r.status.code, 2) << what << ": " << r.out;
    EXPECT_TRUE(OneLine(r.err)) << what << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << what << ": " << r.err;
    EXPECT_FALSE(fs::exists(base + "/" + what + ".yaml")) << what;
    std::ofstream(ds + "/mocap.csv", std::ios::trunc) << mocap;
  };
  // The unedited dataset calibrates (the checks refuse only nonsense).
  ASSERT_TRUE(
      RunProgram("fpr-calibrate", {"handeye", "--quiet", "--dataset", ds, "--out", base + "/good.yaml"}, base + "/good")
          .status.Ok());
  EditRows(ds + "/mocap.csv", [](std::vector<std::string> rows) {
    rows[5].replace(rows[5].find(',') + 1, rows[5].find(',', rows[5].find(',') + 1) - rows[5].find(',') - 1, "nan");
    return rows;
  });
  refused("nan", {}, "the pose is not finite");
  {
    const Result r = RunProgram(
        "fpr-calibrate", {"handeye", "--quiet", "--dataset", ds, "--out", base + "/huge.yaml", "--mocap-mm", "1e308"},
        base + "/huge");
    EXPECT_EQ(r.status.code, 2);
    EXPECT_NE(r.err.find("--mocap-mm: '1e308' is not in (0, 1000]"), std::string::npos) << r.err;
  }
  EditRows(ds + "/mocap.csv", [](std::vector<std::string> rows) {
    // The poses moved one view on, stamps kept: a wrong association.
    std::vector<std::string> out = rows;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const std::string& next = rows[(k + 1) % rows.size()];
      out[k] = rows[k].substr(0, rows[k].find(',')) + next.substr(next.find(','));
    }
    return out;
  });
  refused("shuffled", {}, "more than the stated corner noise explains");
}

TEST(NoNonsenseResult, ARobotSingularWhereItStartsIsRefusedWhenRead) {
  const std::string base = fpr::test::FreshPath("hostile_singular");
  fs::create_directories(base);
  std::string robot = ReadTextFile(std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml");
  // Leg 1's joint moved onto leg 0's.
  const std::string leg1 = "  - {p_PA: [-0.0585, 0.10132497224277932, 0.0], axis_P: [-0.8660254037844386, -0.5, 0.0]}";
  ASSERT_NE(robot.find(leg1), std::string::npos);
  robot.replace(robot.find(leg1), leg1.size(), "  - {p_PA: [0.117, 0.0, 0.0], axis_P: [0.0, 1.0, 0.0]}");
  std::ofstream(base + "/robot.yaml") << robot;
  Result r = RunProgram("fpr-model", {"--robot", base + "/robot.yaml"}, base + "/m");
  EXPECT_EQ(r.status.code, 2) << r.out;
  EXPECT_NE(r.err.find("singular at its nominal configuration"), std::string::npos) << r.err;
  std::string sc = ReadTextFile(std::string(FPR_SOURCE_DIR) + "/data/scenarios/hover.yaml");
  sc.replace(sc.find("robot: ../robots/ls2n-fpr.yaml"), 30, "robot: " + base + "/robot.yaml");
  std::ofstream(base + "/s.yaml") << sc;
  r = RunProgram("fpr-sim", {"--scenario", base + "/s.yaml", "--out", base + "/run"}, base + "/r");
  EXPECT_EQ(r.status.code, 2);
  EXPECT_NE(r.err.find("singular"), std::string::npos) << r.err;
}

// ------------------------------------------------------------- no crash

TEST(NoCrash, AnImageThatDeclaresGigapixelsIsOneBadImageAndTheOthersAreKept) {
  const std::string base = fpr::test::FreshPath("hostile_crash");
  fs::create_directories(base);
  const std::string seq = Flight(base);
  HugePng(base + "/huge.png");
  const std::vector<std::string> common = {
      "--camera", std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml",
      "--marker", "aruco:ARUCO_MIP_36h12",
      "--size",   "0.109"};
  std::vector<std::string> args = common;
  args.insert(args.end(), {"--json", seq + "/images/000000.png", base + "/huge.png", seq + "/images/000001.png"});
  Result r = RunProgram("fpr-detect", args, base + "/d");
  EXPECT_EQ(r.status.code, 1) << r.status.Describe() << ": " << r.err;  // done, one image bad
  const nlohmann::json all = nlohmann::json::parse(r.out);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0]["detections"].size(), 1u);
  EXPECT_NE(all[1]["error"].get<std::string>().find("declares 65535x65535"), std::string::npos);
  EXPECT_EQ(all[2]["detections"].size(), 1u);
  // As a video: refused in one line, no signal.
  args = common;
  args.insert(args.end(), {"--video", base + "/huge.png"});
  r = RunProgram("fpr-detect", args, base + "/v");
  EXPECT_EQ(r.status.code, 2) << r.status.Describe();
  EXPECT_TRUE(OneLine(r.err)) << r.err;
  EXPECT_NE(r.err.find("an image, not a video"), std::string::npos) << r.err;
}

}  // namespace

// ------------------------------------------------------------ keys that write anywhere

// fpr-keys issue --name: a small safe alphabet; a reserved name is its own
// participant's; an existing identity is replaced only with --force, and
// then only by its own (issue 29, item 3).
TEST(KeysWriteOnlyInTheSet, NamesAreCheckedAndAnIdentityIsReplacedOnlyByItself) {
  const std::string base = fpr::test::FreshPath("hostile_keys");
  fs::create_directories(base);
  const std::string keys = base + "/keys";
  ASSERT_TRUE(RunProgram("fpr-keys", {"init", "--out", keys, "--drones", "3"}, base + "/init").status.Ok());
  const std::string drone0 = ReadTextFile(keys + "/drone0/cert.pem");
  for (const std::string& name :
       {std::string("../x"), base + "/abs", std::string("a<b"), std::string("a&b"), std::string("a\"b"),
        std::string("CN=admin,O=evil"), std::string(""), std::string(".hidden"), std::string(70, 'a')}) {
    const Result r = RunProgram("fpr-keys", {"issue", "--keys", keys, "--name", name, "--drone", "1"}, base + "/n");
    EXPECT_EQ(r.status.code, 2) << name << ": " << r.err;
    EXPECT_NE(r.err.find("is not a participant's name"), std::string::npos) << name << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(base + "/x")) << "../x wrote outside the set";
  EXPECT_FALSE(fs::exists(base + "/abs"));
  // drone0 as drone 1, with or without --force: refused, drone 0 unchanged.
  for (const bool force : {false, true}) {
    std::vector<std::string> args = {"issue", "--keys", keys, "--name", "drone0", "--drone", "1"};
    if (force) args.push_back("--force");
    const Result r = RunProgram("fpr-keys", args, base + "/d0");
    EXPECT_EQ(r.status.code, 2) << r.err;
    EXPECT_NE(r.err.find("drone 0's identity"), std::string::npos) << r.err;
  }
  EXPECT_EQ(ReadTextFile(keys + "/drone0/cert.pem"), drone0);
  // Its own identity again: only with --force.
  Result r = RunProgram("fpr-keys", {"issue", "--keys", keys, "--name", "drone0", "--drone", "0"}, base + "/same");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("this identity exists: --force replaces it"), std::string::npos) << r.err;
  EXPECT_EQ(ReadTextFile(keys + "/drone0/cert.pem"), drone0);
  r = RunProgram("fpr-keys", {"issue", "--keys", keys, "--name", "drone0", "--drone", "0", "--force"}, base + "/f");
  EXPECT_TRUE(r.status.Ok()) << r.err;
  EXPECT_NE(ReadTextFile(keys + "/drone0/cert.pem"), drone0);
  // A spare for drone 1, then --force as the operator: not its own.
  ASSERT_TRUE(
      RunProgram("fpr-keys", {"issue", "--keys", keys, "--name", "spare1", "--drone", "1"}, base + "/s").status.Ok());
  const std::string spare = ReadTextFile(keys + "/spare1/cert.pem");
  r = RunProgram("fpr-keys", {"issue", "--keys", keys, "--name", "spare1", "--operator", "--force"}, base + "/so");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("publishes other topics"), std::string::npos) << r.err;
  EXPECT_EQ(ReadTextFile(keys + "/spare1/cert.pem"), spare);
  // What is written is well-formed: the grant names its subject exactly.
  const std::string xml = ReadTextFile(keys + "/spare1/permissions.xml");
  EXPECT_NE(xml.find("<grant name=\"spare1\">"), std::string::npos);
  EXPECT_NE(xml.find("<subject_name>CN=spare1,O=fpr</subject_name>"), std::string::npos);
}

// A program writing a file replaces only a regular file: never a device, a
// folder or a link (mavlink-key --out /dev/null --force replaced /dev/null
// as root), and leaves no temporary behind.
TEST(KeysWriteOnlyInTheSet, AWriterReplacesOnlyARegularFile) {
  const std::string base = fpr::test::FreshPath("hostile_writer");
  fs::create_directories(base + "/folder");
  Result r = RunProgram("fpr-keys", {"mavlink-key", "--out", "/dev/null", "--force"}, base + "/null");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("/dev/null: is a character device"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_character_file("/dev/null")) << "/dev/null was replaced";
  r = RunProgram("fpr-keys", {"mavlink-key", "--out", base + "/folder", "--force"}, base + "/dir");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("is a folder"), std::string::npos) << r.err;
  std::ofstream(base + "/victim") << "not ours";
  fs::create_symlink(base + "/victim", base + "/link");
  r = RunProgram("fpr-keys", {"mavlink-key", "--out", base + "/link", "--force"}, base + "/link");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("is a symbolic link"), std::string::npos) << r.err;
  EXPECT_EQ(ReadTextFile(base + "/victim"), "not ours");
  ASSERT_TRUE(RunProgram("fpr-keys", {"mavlink-key", "--out", base + "/key"}, base + "/ok").status.Ok());
  EXPECT_EQ(fs::file_size(base + "/key"), 32u);
  EXPECT_EQ(fs::status(base + "/key").permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(base)) {
    const std::string n = e.path().filename().string();
    EXPECT_EQ(n.find(".partial"), std::string::npos) << e.path();
    EXPECT_EQ(n.find(".tmp-"), std::string::npos) << e.path();
  }
}

// ------------------------------------------------------------ inputs that never end

// A configuration file is a regular file of bounded size: /dev/zero, a FIFO
// with no writer, /dev/urandom and links to them are refused at once; a
// YAML alias bomb is refused, not expanded (issue 29, item 4).
TEST(InputsThatNeverEnd, DevicesFifosAndAliasBombsAreRefusedAtOnce) {
  const std::string base = fpr::test::FreshPath("hostile_endless");
  fs::create_directories(base);
  ASSERT_EQ(::mkfifo((base + "/fifo").c_str(), 0600), 0);
  fs::create_symlink("/dev/zero", base + "/zero-link");
  std::ofstream bomb(base + "/bomb.yaml");
  bomb << "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int k = 1; k <= 9; ++k) {
    bomb << "a" << k << ": &a" << k << " [";
    for (int j = 0; j < 10; ++j) bomb << (j ? ", " : "") << "*a" << k - 1;
    bomb << "]\n";
  }
  bomb.close();
  ASSERT_LT(fs::file_size(base + "/bomb.yaml"), 3000u);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"/dev/zero", "is a character device"},         {"/dev/urandom", "is a character device"},
      {base + "/zero-link", "is a character device"}, {base + "/fifo", "is a FIFO"},
      {base + "/bomb.yaml", "an alias bomb"},
  };
  for (const auto& [path, expected] : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    const Result r = RunProgram("fpr-model", {"--robot", path}, base + "/model");
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.status.code, 2) << path << ": " << r.status.Describe() << " " << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << path << ": " << r.err;
    EXPECT_LT(s, 60.0) << path << " was read, not refused";  // a bound against a hang, not a timing
  }
}

// The main thread of `pid` is blocked opening a FIFO (waiting for a writer).
bool BlockedOnAFifo(pid_t pid) {
  return ReadTextFile("/proc/" + std::to_string(pid) + "/wchan").find("wait_for_partner") != std::string::npos;
}

// Ctrl-C works at any moment (issue 29, item 4). fpr-drone whose camera is a
// GStreamer filesrc on a FIFO blocks in open(2) until a writer comes; with
// std::signal's restarting handler, SIGINT there was counted and never acted
// on (it ran on until SIGKILL). Now a signal before the loop ends the start at
// once. fpr-teleop waiting for a simulator's /clock is the other wait there is.
TEST(InputsThatNeverEnd, CtrlCEndsTheFlightProgramsWhileTheyStart) {
  const std::string base = fpr::test::FreshPath("hostile_ctrl_c");
  fs::create_directories(base);
  ASSERT_EQ(::mkfifo((base + "/camera").c_str(), 0600), 0);
  const std::string robot = std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml";
  std::ofstream(base + "/drone.yaml")
      << "format: fpr-drone/1\ndrone: 0\nrobot: " << robot << "\ncamera:\n  calibration: " << FPR_SOURCE_DIR
      << "/data/cameras/rpi-v2-640x480.yaml\n  source: \"gst:filesrc location=" << base
      << "/camera ! appsink\"\nextrinsics: " << FPR_SOURCE_DIR << "/data/extrinsics/ls2n-nominal-drone0.yaml"
      << "\nautopilot:\n  url: \"udp://127.0.0.1:9\"\n  sysid: 1\n  signing_key: null\nnetwork:\n  domain: "
      << 20 + ::getpid() % 150 << "\n  security: off\n";
  {
    fpr::io::ChildProcess drone = fpr::io::ChildProcess::Start(
        {Bin("fpr-drone"), "--config", base + "/drone.yaml", "--dry-run", "--log", base + "/log"},
        {base + "/drone.out", base + "/drone.err"});
    bool blocked = false;
    for (int k = 0; k < 600 && !blocked && drone.running(); ++k) {
      blocked = BlockedOnAFifo(drone.pid());
      if (!blocked) drone.Wait(0.05);
    }
    ASSERT_TRUE(blocked) << "fpr-drone never reached the camera's open: " << ReadTextFile(base + "/drone.err");
    ::kill(drone.pid(), SIGINT);  // the program only, as a terminal's Ctrl-C would reach it
    const std::optional<fpr::io::ExitStatus> s = drone.Wait(20.0);  // a bound against a hang, not a timing
    ASSERT_TRUE(s.has_value()) << "fpr-drone went on after Ctrl-C, blocked in the camera's open";
    EXPECT_EQ(s->code, 130) << s->Describe();
    EXPECT_NE(ReadTextFile(base + "/drone.err").find("fpr-drone: interrupted while starting (nothing was flown)"),
              std::string::npos)
        << ReadTextFile(base + "/drone.err");
  }
  {
    fpr::io::ChildProcess teleop =
        fpr::io::ChildProcess::Start({Bin("fpr-teleop"), "--robot", robot, "--security", "off", "--domain",
                                      std::to_string(20 + ::getpid() % 150), "--lockstep", "--quiet"},
                                     {base + "/teleop.out", base + "/teleop.err", "/dev/null"});
    teleop.Wait(2.0);  // into its wait for /clock (a signal before it ends the start too)
    ASSERT_TRUE(teleop.running()) << ReadTextFile(base + "/teleop.err");
    ::kill(teleop.pid(), SIGINT);
    const std::optional<fpr::io::ExitStatus> s = teleop.Wait(20.0);
    ASSERT_TRUE(s.has_value()) << "fpr-teleop went on after Ctrl-C";
    EXPECT_EQ(s->code, 130) << s->Describe() << ": " << ReadTextFile(base + "/teleop.err");
  }
}

// ------------------------------------------------------------ studies and SITL

// fpr-study: a plan validates what it plans (numbers, ranges, seeds, the
// realism set); ids are names, not paths; the scripts quote the folder; a
// run carries what it ran, so a plan written again with other values does
// not relabel old runs; a corrupt run is that run's status, not the
// merge's end (issue 29, item 6).
TEST(StudiesAndSitl, APlanIsCheckedItsIdsAreNamesAndStaleOrCorruptRunsAreNotMerged) {
  const std::string base = fpr::test::FreshPath("hostile_study");
  fs::create_directories(base);
  const std::vector<std::string> sweep = {"plan",        "--design",  "sweep",      "--sweep", "zeta_loss",
                                          "--seeds",     "1",         "--duration", "2",       "--estimation",
                                          "noisy-truth", "--realism", "off"};
  const auto plan = [&](const std::string& out, std::vector<std::string> more) {
    std::vector<std::string> args = sweep;
    args.insert(args.end(), {"--out", out});
    args.insert(args.end(), more.begin(), more.end());
    return RunProgram("fpr-study", args, base + "/plan");
  };
  for (const char* bad : {"nan", "inf", "lots", "1.5", "-0.1", "0,,1"}) {
    const Result r = plan(base + "/bad", {"--values", std::string(bad)});
    EXPECT_EQ(r.status.code, 2) << "--values " << bad << ": " << r.err;
    EXPECT_FALSE(fs::exists(base + "/bad/plan.tsv")) << bad;
  }
  Result r = RunProgram(
      "fpr-study",
      {"plan", "--out", base + "/bad", "--design", "sweep", "--sweep", "zeta_loss", "--seeds", ",", "--realism", "off"},
      base + "/seeds");
  EXPECT_EQ(r.status.code, 2) << "no seed: " << r.err;
  r = RunProgram("fpr-study",
                 {"plan", "--out", base + "/bad", "--design", "sweep", "--sweep", "wind", "--realism",
                  std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml"},
                 base + "/robot");
  EXPECT_EQ(r.status.code, 2) << "a robot file as a realism set: " << r.err;

  // A plan's id as a path: refused, nothing written outside.
  fs::create_directories(base + "/esc/study");
  ASSERT_TRUE(plan(base + "/esc/study", {"--values", "0"}).status.Ok());
  std::string tsv = ReadTextFile(base + "/esc/study/plan.tsv");
  const std::size_t line = tsv.find("\ns00001");
  ASSERT_NE(line, std::string::npos) << tsv;
  tsv.replace(line + 1, 6, "../../escaped");
  std::ofstream(base + "/esc/study/plan.tsv") << tsv;
  r = RunProgram("fpr-study", {"exec", base + "/esc/study", "--index", "1"}, base + "/exec");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("is not a run id"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(base + "/escaped"));

  // Scripts in a folder named with shell syntax: the folder is only a name.
  const std::string odd = base + "/st'$(touch " + base + "/PWNED)';x";
  ASSERT_TRUE(plan(odd, {"--values", "0"}).status.Ok());
  ASSERT_TRUE(RunProgram("fpr-study", {"scripts", odd}, base + "/scripts").status.Ok());
  if (fpr::io::RunProcess({"sh", "-c", "command -v parallel"}, {"/dev/null", "/dev/null"}, 10).Ok()) {
    const Result p = RunProgram("/bin/bash", {odd + "/parallel.sh"}, base + "/parallel");
    EXPECT_TRUE(p.status.Ok()) << p.err << p.out;
    EXPECT_TRUE(fs::exists(odd + "/results.csv"));
  }
  EXPECT_FALSE(fs::exists(base + "/PWNED"));

  // Run at 0, re-plan at 0.5 with the same ids: the old run is stale, not 0.5.
  const std::string study = base + "/stale";
  ASSERT_TRUE(plan(study, {"--values", "0"}).status.Ok());
  ASSERT_TRUE(RunProgram("fpr-study", {"run", study}, base + "/run").status.Ok());
  ASSERT_TRUE(plan(study, {"--values", "0.5", "--force"}).status.Ok());
  r = RunProgram("fpr-study", {"merge", study, "--no-plots"}, base + "/merge");
  EXPECT_NE(ReadTextFile(study + "/results.csv").find(",0.5,stale"), std::string::npos)
      << ReadTextFile(study + "/results.csv");
  EXPECT_NE(r.err.find("stale"), std::string::npos) << r.err;
  // A corrupt metrics.json: that run's status, named; the merge goes on.
  ASSERT_TRUE(RunProgram("fpr-study", {"run", study}, base + "/run2").status.Ok());
  std::ofstream(study + "/runs/s00001/metrics.json") << "{\"cut short";
  r = RunProgram("fpr-study", {"merge", study, "--no-plots"}, base + "/merge2");
  EXPECT_NE(ReadTextFile(study + "/results.csv").find(",corrupt"), std::string::npos);
  EXPECT_NE(r.err.find("runs/s00001/metrics.json"), std::string::npos) << r.err;
  // A value of the wrong kind is corruption too, and the error names its key
  // (it used to be skipped: the run was merged without its figure).
  std::ofstream(study + "/runs/s00001/metrics.json") << "{\"crashed\": false, \"roll_rmse_deg\": \"x\"}";
  r = RunProgram("fpr-study", {"merge", study, "--no-plots"}, base + "/merge3");
  EXPECT_NE(ReadTextFile(study + "/results.csv").find(",corrupt"), std::string::npos);
  EXPECT_NE(r.err.find("runs/s00001/metrics.json: key '/roll_rmse_deg' must be a number, not string (\"x\")"),
            std::string::npos)
      << r.err;
  // The study's own file: its name and the key.
  std::string meta = ReadTextFile(study + "/study.json");
  const std::size_t design = meta.find("\"design\": \"sweep\"");
  ASSERT_NE(design, std::string::npos) << meta;
  meta.replace(design, std::string("\"design\": \"sweep\"").size(), "\"design\": 3");
  std::ofstream(study + "/study.json") << meta;
  r = RunProgram("fpr-study", {"merge", study, "--no-plots"}, base + "/merge4");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find(study + "/study.json: key '/design' must be a string, not number (3)"), std::string::npos)
      << r.err;
}

// fpr-sitl: event times finite, >= 0 and inside the scenario; a duration a
// program can be given (1e300 reached fpr-drone as -2147483648).
TEST(StudiesAndSitl, SitlEventTimesAndDurationsAreChecked) {
  const std::string base = fpr::test::FreshPath("hostile_sitl");
  fs::create_directories(base);
  for (const std::vector<std::string>& extra : {std::vector<std::string>{"--kill-drone", "0@nan"},
                                                {"--kill-drone", "0@-1"},
                                                {"--kill-drone", "0@inf"},
                                                {"--restart-drone", "1@1e9"},
                                                {"--duration", "1e300"},
                                                {"--duration", "nan"},
                                                {"--kill-operator", "-3"}}) {
    std::vector<std::string> args = {"--scenario", "hover", "--out", base + "/run"};
    args.insert(args.end(), extra.begin(), extra.end());
    const Result r = RunProgram("fpr-sitl", args, base + "/sitl");
    EXPECT_EQ(r.status.code, 2) << extra[0] << " " << extra[1] << ": " << r.status.Describe() << " " << r.err;
    EXPECT_FALSE(fs::exists(base + "/run/metrics.json"));
  }
}

// A drone file for one quadrotor of the prototype on a recorded sequence,
// unsigned and unsecured on loopback: `extra` is appended (a log section).
std::string WriteDroneFile(const std::string& base, const std::string& extrinsics, int port, int domain,
                           const std::string& extra = "") {
  const std::string robot = std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml";
  const std::string path = base + "/drone.yaml";
  std::ofstream(path) << "format: fpr-drone/1\ndrone: 0\nrobot: " << robot << "\ncamera:\n  calibration: " << base
                      << "/seq/camera.yaml\n  source: \"sequence:" << base << "/seq\"\nextrinsics: " << extrinsics
                      << "\nautopilot:\n  url: \"udp://127.0.0.1:" << port
                      << "\"\n  sysid: 1\n  signing_key: null\nnetwork:\n  domain: " << domain << "\n  security: off\n"
                      << extra;
  return path;
}
const std::string kNominalExtrinsics = std::string(FPR_SOURCE_DIR) + "/data/extrinsics/ls2n-nominal-drone0.yaml";

// ------------------------------------------------------------ the flight program and its log

// A full disk never ends a flight (issue 29, item 5): fpr-drone logs into an
// 8 MiB file system in a mount namespace of the test's own, every frame's
// image on, the PX4 stand-in on loopback; the images fill it within a
// second, the log degrades (images first, then the held reserve freed for
// the CSVs), the program runs to its --duration, exits 0 and writes
// summary.json saying what was lost.
TEST(TheFlightLog, AFullDiskDegradesTheLogAndNeverEndsTheFlight) {
  if (!RootWithMountNamespaces()) GTEST_SKIP() << "needs root and unshare -m (mount namespaces)";
  const std::string base = fpr::test::FreshPath("hostile_drone_disk");
  fs::create_directories(base + "/mnt");
  const std::string robot = std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml";
  ASSERT_TRUE(
      RunProgram("fpr-synth-sequence",
                 {"--out", base + "/seq", "--camera", std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml",
                  "--flight", "paper-like", "--robot", robot, "--leg", "0", "--duration", "12", "--seed", "4"},
                 base + "/synth")
          .status.Ok());
  const int port = 31000 + ::getpid() % 1000;
  WriteDroneFile(base, base + "/seq/extrinsics.yaml", port, 20 + ::getpid() % 150, "log:\n  images_every: 1\n");
  const std::string mnt = base + "/mnt";
  const std::string script =
      "mount -t tmpfs -o size=8m tmpfs '" + mnt + "' || exit 99; '" + std::string(FPR_NODE_EXECUTABLE) + "' '" +
      std::string(FPR_SOURCE_DIR) + "/tests/comms/px4_standin.js' '" + FPR_NPM_MODULES + "' " + std::to_string(port) +
      " --still --duration 30 > '" + base + "/standin.out' 2>&1 & standin=$!; '" + Bin("fpr-drone") + "' --config '" +
      base + "/drone.yaml' --dry-run --duration 8 --log '" + mnt +
      "/log'; echo \"exit=$?\"; kill $standin; wait $standin; cat '" + mnt + "/log/summary.json'";
  const Result r = RunProgram("/usr/bin/unshare", {"-m", "sh", "-c", script}, base + "/drone");
  ASSERT_NE(r.status.code, 99) << r.err;
  EXPECT_NE(r.out.find("exit=0"), std::string::npos) << r.out << r.err.substr(0, 4000);
  EXPECT_NE(r.err.find("the log degrades (images stopped)"), std::string::npos) << r.err.substr(0, 4000);
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err.substr(0, 4000);
  const std::size_t json_at = r.out.find('{');
  ASSERT_NE(json_at, std::string::npos) << "no summary.json: " << r.out;
  const nlohmann::json summary = nlohmann::json::parse(r.out.substr(json_at), nullptr, false);
  ASSERT_FALSE(summary.is_discarded()) << r.out;
  EXPECT_GE(summary["log"]["failures"].get<long>(), 1);
  EXPECT_NE(summary["log"]["state"].get<std::string>().find("images stopped"), std::string::npos) << summary["log"];
}

// --log DIR --force replaces a flight log, and only one: a sequence dataset
// is refused before anything in it is deleted.
TEST(TheFlightLog, ForceReplacesOnlyAFlightLogAndChecksBeforeDeleting) {
  const std::string base = fpr::test::FreshPath("hostile_drone_force");
  fs::create_directories(base);
  ASSERT_TRUE(RunProgram("fpr-synth-sequence",
                         {"--out", base + "/seq", "--camera",
                          std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml", "--frames", "3"},
                         base + "/synth")
                  .status.Ok());
  WriteDroneFile(base, kNominalExtrinsics, 32000 + ::getpid() % 1000, 20 + ::getpid() % 150);
  const std::string meta = ReadTextFile(base + "/seq/meta.yaml");
  const Result r =
      RunProgram("fpr-drone",
                 {"--config", base + "/drone.yaml", "--dry-run", "--duration", "1", "--log", base + "/seq", "--force"},
                 base + "/drone");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("holds a sequence dataset, not a flight log"), std::string::npos) << r.err;
  EXPECT_EQ(ReadTextFile(base + "/seq/meta.yaml"), meta) << "nothing deleted";
}

// ------------------------------------------------------------ what the operator is told

// An arm pressed before the drone is ready is refused, with its reason,
// where the operator looks: fpr-teleop's output, the drone's status and
// transitions.csv; a drone whose autopilot never answered shows its link as
// "wait" and its agent "idle", not "LOST" and "failsafe" (issue 29, item 8).
TEST(TheOperatorIsTold, AnArmBeforeTheDroneIsReadyIsRefusedWhereTheOperatorLooks) {
  const std::string base = fpr::test::FreshPath("hostile_refusal");
  fs::create_directories(base);
  ::setenv("CYCLONEDDS_URI", fpr::comms::kLoopbackOnlyConfig, 1);
  const std::string robot = std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml";
  ASSERT_TRUE(RunProgram("fpr-synth-sequence",
                         {"--out", base + "/seq", "--camera",
                          std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml", "--frames", "3"},
                         base + "/synth")
                  .status.Ok());
  const int domain = 30 + ::getpid() % 150;
  WriteDroneFile(base, kNominalExtrinsics, 33000 + ::getpid() % 1000, domain);
  std::ofstream(base + "/script.yaml") << "format: fpr-teleop-script/1\nsteps:\n  - {t: 2.0, action: arm}\n"
                                       << "  - {t: 4.0, action: end}\n";
  fpr::io::ChildProcess drone = fpr::io::ChildProcess::Start(
      {Bin("fpr-drone"), "--config", base + "/drone.yaml", "--duration", "8", "--log", base + "/log"},
      {base + "/drone.out", base + "/drone.out"});
  const Result teleop = RunProgram(
      "fpr-teleop",
      {"--robot", robot, "--security", "off", "--domain", std::to_string(domain), "--script", base + "/script.yaml"},
      base + "/teleop");
  drone.Signal(SIGINT);
  const std::optional<fpr::io::ExitStatus> s = drone.Wait(30.0);
  ASSERT_TRUE(s && s->Ok()) << (s ? s->Describe() : "still running") << ReadTextFile(base + "/drone.out");
  EXPECT_TRUE(teleop.status.Ok()) << teleop.err;
  EXPECT_NE(teleop.err.find("arm refused: this drone is connecting"), std::string::npos) << teleop.err;
  EXPECT_NE(teleop.err.find("the autopilot's heartbeat"), std::string::npos) << "the reason names what is missing";
  EXPECT_NE(ReadTextFile(base + "/log/transitions.csv").find("connecting,connecting,arm refused"), std::string::npos)
      << ReadTextFile(base + "/log/transitions.csv");
  // The final table: the link never answered, the agent not flying.
  const std::size_t row = teleop.err.rfind("\n0     connecting");
  ASSERT_NE(row, std::string::npos) << teleop.err;
  const std::string line = teleop.err.substr(row + 1, teleop.err.find('\n', row + 1) - row - 1);
  EXPECT_NE(line.find(" idle "), std::string::npos) << line;
  EXPECT_NE(line.find(" wait "), std::string::npos) << line;
  EXPECT_EQ(line.find("LOST"), std::string::npos) << line;
  EXPECT_EQ(line.find("failsafe"), std::string::npos) << line;
}

// ------------------------------------------------------------ nonsense accepted, success on nothing

// A checker that finds a problem exits non-zero; nonsense sizes, a typo in a
// marker family, an empty input and options that would do nothing are
// refused, not flown or reported as success (issue 29, item 7).
TEST(NoNonsenseResult, NonsenseAndEmptyInputsAreRefusedAndProblemsExitNonZero) {
  const std::string base = fpr::test::FreshPath("hostile_nonsense");
  fs::create_directories(base);
  const std::string robot_text = ReadTextFile(std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml");
  const auto robot_with = [&](const std::string& from, const std::string& to, const std::string& name) {
    std::string t = robot_text;
    const std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    std::ofstream(base + "/" + name) << t;
    return base + "/" + name;
  };
  // fpr-model: infeasible nominal (exit 1), a 1e6 m leg and an unknown family (exit 2).
  Result r =
      RunProgram("fpr-model",
                 {"--robot", robot_with("nominal_leg_angles_deg: 50", "nominal_leg_angles_deg: 5", "infeasible.yaml")},
                 base + "/m1");
  EXPECT_EQ(r.status.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("NOT feasible"), std::string::npos) << r.out;
  r = RunProgram("fpr-model", {"--robot", robot_with("  length: 1.043", "  length: 1e6", "leg.yaml")}, base + "/m2");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("leg.length"), std::string::npos) << r.err;
  r = RunProgram("fpr-model", {"--robot", robot_with("ARUCO_MIP_36h12", "ARUCO_NOPE", "family.yaml")}, base + "/m3");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("unknown marker family"), std::string::npos) << r.err;
  // fpr-synth-sequence: a 1x1 camera, fx = 1e-9, a 1e-9 m marker.
  const std::string camera_text = ReadTextFile(std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml");
  std::string tiny = camera_text;
  tiny.replace(tiny.find("image_width: 640"), 16, "image_width: 1");
  tiny.replace(tiny.find("image_height: 480"), 17, "image_height: 1");
  std::ofstream(base + "/tiny.yaml") << tiny;
  std::string nofocal = camera_text;
  nofocal.replace(nofocal.find("data: [530.0"), 12, "data: [1e-9");
  std::ofstream(base + "/nofocal.yaml") << nofocal;
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--camera", base + "/tiny.yaml"},
        {"--camera", base + "/nofocal.yaml"},
        {"--camera", std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml", "--size", "1e-9"}}) {
    std::vector<std::string> all = args;
    all.insert(all.end(), {"--out", base + "/seq", "--frames", "2"});
    r = RunProgram("fpr-synth-sequence", all, base + "/s");
    EXPECT_EQ(r.status.code, 2) << args[1] << ": " << r.err;
    EXPECT_FALSE(fs::exists(base + "/seq/meta.yaml"));
  }
  // fpr-sim: options that would do nothing.
  r = Hover(base + "/r1", base + "/sim1", {"--realism-off", "lighting"});
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("no realism set"), std::string::npos) << r.err;
  r = Hover(base + "/r2", base + "/sim2",
            {"--realism", "paper-prototype", "--realism-only", "lighting", "--realism-off", "lighting"});
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("contradict"), std::string::npos) << r.err;
  // fpr-sim: a robot that would start inside a board.
  std::string contact = ReadTextFile(std::string(FPR_SOURCE_DIR) + "/data/scenarios/contact.yaml");
  contact.replace(contact.find("center: [0, 0, 1.74]"), 20, "center: [0, 0, 1.5]");
  contact.replace(contact.find("robot: "), 7, "robot: " + std::string(FPR_SOURCE_DIR) + "/data/robots/");
  std::ofstream(base + "/inside.yaml") << contact;
  r = RunProgram("fpr-sim", {"--scenario", base + "/inside.yaml", "--quiet", "--out", base + "/inside"}, base + "/in");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("holds part of the robot at its start"), std::string::npos) << r.err;
  // An option that would do nothing: the leg rates from the relative motion need the filter's velocity.
  r = RunProgram("fpr-sim", {"--scenario", "hover", "--velocity-from-geometry", "--quiet", "--out", base + "/vg"},
                 base + "/vg");
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("--velocity-from-geometry needs --estimation vision and --pipeline ours"), std::string::npos)
      << r.err;
  // fpr-detect and fpr-replay: a sequence with no frames; fpr-detect: a file that is no video.
  ASSERT_TRUE(RunProgram("fpr-synth-sequence",
                         {"--camera", std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml", "--out",
                          base + "/empty", "--frames", "1"},
                         base + "/e")
                  .status.Ok());
  const std::string images = ReadTextFile(base + "/empty/images.csv");
  std::ofstream(base + "/empty/images.csv") << images.substr(0, images.find('\n') + 1);
  r = RunProgram("fpr-detect", {"--sequence", base + "/empty"}, base + "/d1");
  EXPECT_EQ(r.status.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("no image in it"), std::string::npos) << r.err;
  // fpr-replay of it said "0 frames, marker in 0.0 %" and exited 0.
  r = RunProgram("fpr-replay", {"--sequence", base + "/empty", "--out", base + "/empty_replay"}, base + "/rp");
  EXPECT_EQ(r.status.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find(base + "/empty/images.csv: no frames in the sequence"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(base + "/empty_replay/metrics.json"));
  std::ofstream(base + "/notvideo.mp4") << "not a video";
  r = RunProgram("fpr-detect",
                 {"--camera", std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml", "--marker", "tag36h11",
                  "--size", "0.1", "--video", base + "/notvideo.mp4"},
                 base + "/d2");
  EXPECT_EQ(r.status.code, 2) << r.err;
}
