// fpr-calibrate as a user runs it: synthetic data with a known truth in,
// calibration files out, checked against the truth; bad input refused with
// a one-line reason and exit code 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "../support/command.h"
#include "fpr/common/pose.h"
#include "fpr/io/camera_io.h"
#include "fpr/io/extrinsics.h"

namespace {

namespace fs = std::filesystem;
using fpr::test::CommandResult;
using fpr::test::TempPath;

CommandResult Calibrate(const std::string& args) { return fpr::test::RunTool("fpr-calibrate", args); }

bool OneLineError(const CommandResult& r) {
  return r.exit_code == 2 && r.err.find("fpr-calibrate: ") == 0 && r.err.find('\n') == r.err.size() - 1;
}

TEST(FprCalibrateCli, HelpOnEachSubcommand) {
  for (const char* sub : {"", "intrinsics", "handeye", "check", "synth", "synth intrinsics", "synth handeye"}) {
    const CommandResult r = Calibrate(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub << r.err;
    EXPECT_NE(r.out.find("--"), std::string::npos) << sub;
  }
  EXPECT_NE(Calibrate("intrinsics --help").out.find("aprilgrid:COLSxROWS"), std::string::npos);
  EXPECT_NE(Calibrate("").exit_code, 0);  // a subcommand is required
}

TEST(FprCalibrateCli, IntrinsicsFromSyntheticBoardViews) {
  const std::string dir = fpr::test::FreshPath("intr");
  const std::string board = "aprilgrid:6x6:0.03:0.3";
  ASSERT_EQ(Calibrate("synth intrinsics --board " + board + " --views 20 --out " + dir).exit_code, 0);
  const std::string cam = dir + "/camera.yaml", xml = dir + "/camera.xml", report = dir + "/report.md";
  const CommandResult r = Calibrate("intrinsics --quiet --board " + board + " --folder " + dir + "/images --out " +
                                    cam + " --visp-xml " + xml + " --report " + report + " --name test_cam");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("20 of 20 views used"), std::string::npos) << r.out;
  const fpr::vision::CameraModel truth = fpr::io::LoadCamera(dir + "/truth/camera.yaml");
  const fpr::vision::CameraModel got = fpr::io::LoadCamera(cam);
  EXPECT_EQ(got.name, "test_cam");
  EXPECT_LT(std::abs(got.fx / truth.fx - 1), 0.001);
  EXPECT_LT(std::abs(got.fy / truth.fy - 1), 0.001);
  EXPECT_LT(std::hypot(got.cx - truth.cx, got.cy - truth.cy), 0.5);
  EXPECT_NEAR(fpr::io::LoadVispXml(xml).fx, got.fx, 1e-6);
  EXPECT_NE(fpr::test::ReadTextFile(report).find("| fx (px) |"), std::string::npos);
  // check, the pre-flight gate: the new calibration on the same views
  // holds against the RMS its report states; each intrinsic moved by 10 px
  // no longer holds (exit 1), and the verdict comes first.
  const std::string text = fpr::test::ReadTextFile(report);
  const std::size_t at = text.find("Global reprojection RMS ");
  ASSERT_NE(at, std::string::npos);
  const std::string rms = std::to_string(std::stod(text.substr(at + 24)));
  const std::string check = "check --board " + board + " --folder " + dir + "/images --expected-rms " + rms;
  CommandResult c = Calibrate(check + " --camera " + cam);
  ASSERT_EQ(c.exit_code, 0) << c.err << c.out;
  EXPECT_EQ(c.out.rfind("the intrinsics holds:", 0), 0u) << c.out;
  EXPECT_NE(c.out.find("board in 20 of 20 images"), std::string::npos) << c.out;
  EXPECT_EQ(c.out.find("view_000"), std::string::npos) << "per-view lines only with --views";
  c = Calibrate(check + " --camera " + cam + " --views");
  EXPECT_NE(c.out.find("view_000"), std::string::npos) << c.out;
  for (int k = 0; k < 4; ++k) {
    fpr::vision::CameraModel moved = got;
    (k == 0 ? moved.fx : k == 1 ? moved.fy : k == 2 ? moved.cx : moved.cy) += 10.0;
    const std::string file = dir + "/moved" + std::to_string(k) + ".yaml";
    fpr::io::SaveCameraInfoYaml(moved, file);
    c = Calibrate(check + " --camera " + file);
    EXPECT_EQ(c.exit_code, 1) << "intrinsic " << k << " moved by 10 px: " << c.out << c.err;
    EXPECT_EQ(c.out.rfind("the intrinsics no longer holds:", 0), 0u) << c.out;
  }
  c = Calibrate("check --board " + board + " --folder " + dir + "/images --camera " + cam);
  EXPECT_EQ(c.exit_code, 2) << "no RMS to hold it against";
  EXPECT_NE(c.err.find("--expected-rms"), std::string::npos) << c.err;
}

// The live window under a virtual X server (xvfb-run, installed by
// scripts/setup): frames from a folder stand in for the camera, keys come
// scripted one per frame (c: take, u: undo, .: none), the window is saved.
TEST(FprCalibrateCli, LiveModeUnderXvfbTakesUndoesAndShowsTheViews) {
  if (fpr::test::RunCommand("command -v xvfb-run").exit_code != 0) {
    GTEST_SKIP() << "xvfb-run not installed (scripts/setup installs it)";
  }
  const std::string dir = fpr::test::FreshPath("live");
  const std::string board = "aprilgrid:6x6:0.03:0.3";
  ASSERT_EQ(Calibrate("synth intrinsics --board " + board + " --views 12 --seed 7 --out " + dir).exit_code, 0);
  const std::string shot = dir + "/window.png", cam = dir + "/camera.yaml";
  // 12 frames: take 3, undo 1, skip 1, take 6: 8 views.
  const CommandResult r =
      fpr::test::RunCommand("xvfb-run -a -s '-screen 0 1024x768x24 -noreset' " + std::string(FPR_BINARY_DIR) +
                            "/bin/fpr-calibrate intrinsics --live " + "--board " + board + " --folder " + dir +
                            "/images --keys cccu.cccccc --screenshot " + shot + " --out " + cam);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("8 of 8 views used"), std::string::npos) << r.out;
  const cv::Mat img = cv::imread(shot, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 480);
  // The overlay is drawn: green crosses on the current points, yellow text,
  // cyan points of the views taken (the rendered scene itself is grey).
  int green = 0, yellow = 0, cyan = 0;
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      const cv::Vec3b p = img.at<cv::Vec3b>(v, u);  // BGR
      green += p[1] > 200 && p[0] < 60 && p[2] < 60;
      yellow += p[1] > 200 && p[2] > 200 && p[0] < 60;
      cyan += p[0] > 200 && p[1] > 200 && p[2] < 60;
    }
  }
  EXPECT_GT(green, 500);
  EXPECT_GT(yellow, 100);
  EXPECT_GT(cyan, 200);
  const fpr::vision::CameraModel got = fpr::io::LoadCamera(cam);
  EXPECT_LT(std::abs(got.fx / 530.0 - 1), 0.002);
  // Without a display: a one-line reason.
  const CommandResult none = fpr::test::RunCommand("env -u DISPLAY " + std::string(FPR_BINARY_DIR) +
                                                   "/bin/fpr-calibrate intrinsics --live --board " + board +
                                                   " --folder " + dir + "/images --out " + dir + "/x.yaml");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("needs an X display"), std::string::npos) << none.err;
}

// From a video file (Motion-JPEG, as a phone or webcam records), one frame
// in two taken.
TEST(FprCalibrateCli, IntrinsicsFromAVideo) {
  const std::string dir = fpr::test::FreshPath("intr_video");
  const std::string board = "chessboard:9x6:0.025";
  ASSERT_EQ(Calibrate("synth intrinsics --board " + board + " --views 24 --seed 9 --out " + dir).exit_code, 0);
  const std::string video = dir + "/shots.avi";
  {
    cv::VideoWriter writer(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(640, 480), false);
    ASSERT_TRUE(writer.isOpened());
    std::vector<std::string> files;
    for (const auto& f : fs::directory_iterator(dir + "/images")) files.push_back(f.path().string());
    std::sort(files.begin(), files.end());
    for (const std::string& f : files) writer.write(cv::imread(f, cv::IMREAD_GRAYSCALE));
  }
  const CommandResult r =
      Calibrate("intrinsics --quiet --board " + board + " --video " + video + " --every 2 --out " + dir + "/cam.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("of 12 views used"), std::string::npos) << r.out;
  const fpr::vision::CameraModel got = fpr::io::LoadCamera(dir + "/cam.yaml");
  EXPECT_LT(std::abs(got.fx / 530.0 - 1), 0.005);  // through JPEG compression
}

TEST(FprCalibrateCli, IntrinsicsBadInput) {
  const std::string dir = fpr::test::FreshPath("intr_bad");
  fs::create_directories(dir + "/blank");
  fs::create_directories(dir + "/sizes");
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  for (int k = 0; k < 5; ++k) cv::imwrite(dir + "/blank/" + std::to_string(k) + ".png", blank);
  cv::imwrite(dir + "/sizes/a.png", blank);
  cv::imwrite(dir + "/sizes/b.png", cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)));
  const std::string board = " --board chessboard:9x6:0.025 --out " + dir + "/cam.yaml --quiet";
  CommandResult r = Calibrate("intrinsics --folder " + dir + "/blank" + board);
  EXPECT_TRUE(OneLineError(r)) << r.err;
  EXPECT_NE(r.err.find("got 0 of 5"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("board not found"), std::string::npos) << r.err;
  r = Calibrate("intrinsics --folder " + dir + "/sizes" + board);
  EXPECT_TRUE(OneLineError(r)) << r.err;
  EXPECT_NE(r.err.find("320x240 but the first was 640x480"), std::string::npos) << r.err;
  r = Calibrate("intrinsics --folder " + dir + "/missing" + board);
  EXPECT_TRUE(OneLineError(r)) << r.err;
  r = Calibrate("intrinsics --folder " + dir + "/blank --board chessboard:9x6 --out x.yaml");
  EXPECT_TRUE(OneLineError(r)) << r.err;
  EXPECT_NE(r.err.find("chessboard:9x6"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/cam.yaml"));  // nothing written on failure
}

double AngleDeg(const fpr::Pose& a, const fpr::Pose& b) {
  return fpr::RotationAngleBetween(Eigen::Quaterniond(a.linear()), Eigen::Quaterniond(b.linear())) * 180 /
         std::numbers::pi;
}

// Rendered images of the prototype's marker, 100 views, 0.5 mm / 0.05 degree
// motion capture: within the 3 mm / 0.2 degree.
TEST(FprCalibrateCli, HandEyeFromASyntheticDataset) {
  const std::string dir = fpr::test::FreshPath("he");
  ASSERT_EQ(Calibrate("synth handeye --views 100 --seed 3 --out " + dir).exit_code, 0);
  const std::string out = dir + "/extrinsics_calibrated.yaml", report = dir + "/report.md";
  const CommandResult r = Calibrate("handeye --quiet --dataset " + dir + " --out " + out + " --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fpr::io::Extrinsics truth = fpr::io::LoadExtrinsics(dir + "/truth/extrinsics.yaml");
  const fpr::io::Extrinsics got = fpr::io::LoadExtrinsics(out);
  const double bc_mm = 1e3 * (got.X_BC.translation() - truth.X_BC.translation()).norm();
  const double pm_mm = 1e3 * (got.X_PM.translation() - truth.X_PM.translation()).norm();
  std::printf("rendered hand-eye: X_BC %.2f mm %.3f deg, X_PM %.2f mm %.3f deg\n", bc_mm,
              AngleDeg(got.X_BC, truth.X_BC), pm_mm, AngleDeg(got.X_PM, truth.X_PM));
  EXPECT_LT(bc_mm, 3.0);
  EXPECT_LT(pm_mm, 3.0);
  EXPECT_LT(AngleDeg(got.X_BC, truth.X_BC), 0.2);
  EXPECT_LT(AngleDeg(got.X_PM, truth.X_PM), 0.2);
  const std::string text = fpr::test::ReadTextFile(out);
  EXPECT_NE(text.find("covariance_BC: ["), std::string::npos);
  EXPECT_NE(text.find("reprojection_rms_px:"), std::string::npos);
  EXPECT_NE(fpr::test::ReadTextFile(report).find("1-sigma"), std::string::npos);
  // check, the pre-flight gate: the new file holds (exit 0, the verdict
  // first); each transform moved step by step (2, 5, 10 mm; 0.5, 1, 2, 4
  // degrees) no longer holds against the RMS it stored (exit 1) by the last
  // step, and a tenth of a millimetre still holds.
  CommandResult c = Calibrate("check --quiet --dataset " + dir + " --extrinsics " + out);
  ASSERT_EQ(c.exit_code, 0) << c.err << c.out;
  EXPECT_EQ(c.out.rfind("the extrinsics holds:", 0), 0u) << c.out;
  EXPECT_NE(c.out.find("on 100 views"), std::string::npos) << c.out;
  const std::string stored = text.substr(text.find("calibration:\n") + 13);
  const auto rms_of = [](const std::string& s) { return std::stod(s.substr(s.find("reprojection rms ") + 17)); };
  const auto check_moved = [&](int which, bool turn, double amount) {
    fpr::io::Extrinsics wrong = got;
    fpr::Pose& X = which == 0 ? wrong.X_BC : wrong.X_PM;
    if (turn) {
      X.linear() =
          Eigen::AngleAxisd(amount * std::numbers::pi / 180, Eigen::Vector3d(1, 1, 1).normalized()) * X.linear();
    } else {
      X.translation() += amount * 1e-3 * Eigen::Vector3d(1, 1, 1).normalized();
    }
    const std::string file = dir + "/moved.yaml";
    fpr::io::SaveExtrinsics(wrong, file, stored);
    return Calibrate("check --quiet --dataset " + dir + " --extrinsics " + file);
  };
  for (int which = 0; which < 2; ++which) {
    const char* name = which == 0 ? "X_BC" : "X_PM";
    const CommandResult tiny = check_moved(which, false, 0.1);
    EXPECT_EQ(tiny.exit_code, 0) << name << " moved 0.1 mm: " << tiny.out;
    for (const bool turn : {false, true}) {
      const std::vector<double> steps = turn ? std::vector<double>{0.5, 1, 2, 4} : std::vector<double>{2, 5, 10};
      double failed_at = -1;
      for (const double step : steps) {
        const CommandResult w = check_moved(which, turn, step);
        ASSERT_TRUE(w.exit_code == 0 || w.exit_code == 1) << w.err;
        if (w.exit_code == 1) {
          EXPECT_EQ(w.out.rfind("the extrinsics no longer holds:", 0), 0u) << w.out;
          EXPECT_GT(rms_of(w.out), rms_of(c.out));
          failed_at = step;
          break;
        }
      }
      std::printf("check: %s %s no longer holds from %g %s\n", name, turn ? "turned" : "moved", failed_at,
                  turn ? "deg" : "mm");
      EXPECT_GT(failed_at, 0) << name << (turn ? " turned by 4 degrees" : " moved by 10 mm") << " still holds";
    }
  }
  // Hand-measured extrinsics store no RMS: nothing to hold them against.
  fpr::io::SaveExtrinsics(got, dir + "/bare.yaml");
  const CommandResult bare = Calibrate("check --quiet --dataset " + dir + " --extrinsics " + dir + "/bare.yaml");
  EXPECT_EQ(bare.exit_code, 2);
  EXPECT_NE(bare.err.find("reprojection_rms_px"), std::string::npos) << bare.err;
}

// The variant as a lab runs it: a board on the platform for X_BC,
// then the marker's dataset for X_PM with X_BC held; the same poses (same
// seed) as the marker alone.
TEST(FprCalibrateCli, BoardOnThePlatformThenTheMarker) {
  const std::string board = "aprilgrid:3x3:0.035:0.3";
  const std::string bdir = fpr::test::FreshPath("he_board"), mdir = fpr::test::FreshPath("he_marker");
  ASSERT_EQ(Calibrate("synth handeye --views 60 --seed 5 --turn-deg 35 --board " + board + " --out " + bdir).exit_code,
            0);
  ASSERT_EQ(Calibrate("synth handeye --views 60 --seed 5 --turn-deg 35 --out " + mdir).exit_code, 0);
  const std::string bc = bdir + "/bc.yaml", pm = mdir + "/pm.yaml", joint = mdir + "/joint.yaml";
  CommandResult r = Calibrate("handeye --quiet --dataset " + bdir + " --board " + board + " --out " + bc);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("in 60 of 60 images"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| X_PT |"), std::string::npos) << r.out;
  // The board's pose is not the marker's: its file gives X_BC, never X_PM.
  try {
    fpr::io::LoadExtrinsics(bc);
    ADD_FAILURE() << bc << " read as a flight's extrinsics";
  } catch (const fpr::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--hold-bc"), std::string::npos) << e.what();
  }
  r = Calibrate("check --dataset " + mdir + " --extrinsics " + bc);
  EXPECT_TRUE(OneLineError(r)) << r.err;
  EXPECT_NE(r.err.find("X_PT"), std::string::npos) << r.err;
  r = Calibrate("handeye --quiet --dataset " + mdir + " --hold-bc " + bc + " --out " + pm);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Calibrate("handeye --quiet --dataset " + mdir + " --out " + joint);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fpr::io::Extrinsics truth = fpr::io::LoadExtrinsics(mdir + "/truth/extrinsics.yaml");
  const fpr::io::Extrinsics board_truth = fpr::io::LoadExtrinsics(bdir + "/truth/extrinsics.yaml");
  EXPECT_LT((truth.X_BC.translation() - board_truth.X_BC.translation()).norm(), 1e-12);  // one drone
  for (const auto& [name, file] : {std::pair{"board then marker", pm}, std::pair{"marker alone", joint}}) {
    const fpr::io::Extrinsics e = fpr::io::LoadExtrinsics(file);
    const double bc_mm = 1e3 * (e.X_BC.translation() - truth.X_BC.translation()).norm();
    const double pm_mm = 1e3 * (e.X_PM.translation() - truth.X_PM.translation()).norm();
    std::printf("%s: X_BC %.2f mm %.3f deg, X_PM %.2f mm %.3f deg\n", name, bc_mm, AngleDeg(e.X_BC, truth.X_BC), pm_mm,
                AngleDeg(e.X_PM, truth.X_PM));
    EXPECT_LT(bc_mm, 3.0) << name;
    EXPECT_LT(pm_mm, 3.0) << name;
    EXPECT_LT(AngleDeg(e.X_BC, truth.X_BC), 0.2) << name;
    EXPECT_LT(AngleDeg(e.X_PM, truth.X_PM), 0.2) << name;
  }
  // A file without a covariance cannot be held.
  fpr::io::SaveExtrinsics(truth, mdir + "/plain.yaml");
  r = Calibrate("handeye --quiet --dataset " + mdir + " --hold-bc " + mdir + "/plain.yaml --out " + mdir + "/x.yaml");
  EXPECT_TRUE(OneLineError(r)) << r.err;
  EXPECT_NE(r.err.find("covariance_BC"), std::string::npos) << r.err;
}

TEST(FprCalibrateCli, HandEyeBadInput) {
  const std::string dir = fpr::test::FreshPath("he_bad");
  ASSERT_EQ(Calibrate("synth handeye --views 12 --out " + dir).exit_code, 0);
  // The mocap rows stop before the last images.
  std::ifstream in(dir + "/mocap.csv");
  std::string line, kept;
  for (int k = 0; std::getline(in, line) && k < 8; ++k) kept += line + "\n";
  in.close();
  std::ofstream(dir + "/mocap.csv", std::ios::trunc) << kept;
  CommandResult r = Calibrate("handeye --quiet --dataset " + dir + " --out " + dir + "/x.yaml");
  EXPECT_TRUE(OneLineError(r)) << r.err;
  EXPECT_NE(r.err.find("have no motion-capture pose at their stamp"), std::string::npos) << r.err;
  r = Calibrate("handeye --quiet --time-offset --dataset " + dir + " --out " + dir + "/x.yaml");
  EXPECT_TRUE(OneLineError(r)) << r.err;  // still views, one mocap row each: no motion to read an offset from
  EXPECT_NE(r.err.find("20 Hz"), std::string::npos) << r.err;
  fs::remove(dir + "/mocap.csv");
  r = Calibrate("handeye --quiet --dataset " + dir + " --out " + dir + "/x.yaml");
  EXPECT_TRUE(OneLineError(r)) << r.err;
  EXPECT_NE(r.err.find("mocap.csv"), std::string::npos) << r.err;
  r = Calibrate("handeye --quiet --dataset " + dir + "/nothing --out " + dir + "/x.yaml");
  EXPECT_TRUE(OneLineError(r)) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/x.yaml"));
}

TEST(FprCalibrateCli, DegenerateMotionsAreRefusedWithTheMotionsToAdd) {
  const std::string dir = fpr::test::FreshPath("he_degenerate");
  ASSERT_EQ(Calibrate("synth handeye --views 20 --turn-deg 0.5 --out " + dir).exit_code, 0);
  const CommandResult r = Calibrate("handeye --quiet --dataset " + dir + " --out " + dir + "/x.yaml");
  EXPECT_TRUE(OneLineError(r)) << r.err;
  EXPECT_NE(r.err.find("too little rotation"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("add views"), std::string::npos) << r.err;
}

}  // namespace
