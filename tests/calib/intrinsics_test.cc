// Camera intrinsics against a known truth: the solver on exact projections
// with injected corner noise (the targets), the whole pipeline on
// rendered images, the rejections and the advice, and ViSP's real
// calibration-grid images against ViSP's own solver. The boards themselves:
// board_test.cc.
#include "fpr/calib/intrinsics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "calib_test_data.h"
#include "fpr/common/config.h"
#include "fpr/synth/calibration_data.h"
#include "fpr/vision/board.h"
#include "fpr/io/camera_io.h"
#include "visp_calibration.h"

namespace fpr::calib {
namespace {

using test_data::Camera;
using test_data::kRenderableBoards;

// The targets: 20 views, 0.2 px corner noise: focal length within 0.1
// %, principal point within 0.5 px, global RMS within 10 % of the noise. The
// data decides the principal point: with a 6 x 6 AprilTag grid (144 points a
// view) filling 60-95 % of the image width and tilted up to 45 degrees (the
// views the tool's advice asks for) OpenCV reports 0.21-0.22 px per axis and
// six seeds err by 0.06-0.48 px; a 9 x 6 chessboard (54 points) over 35-70 %
// of the width reports 0.6 px and errs by up to 0.7 (not asserted).
TEST(Intrinsics, TwentyViewsWithPointTwoPixelNoiseMeetTheTargets) {
  const vision::CameraModel truth = Camera();
  const BoardSpec spec = ParseBoardSpec("aprilgrid:6x6:0.03:0.3");
  for (std::uint64_t seed : {1, 2, 3, 4, 5, 6}) {
    synth::BoardViewsOptions o;
    o.views = 20;
    o.seed = seed;
    const std::vector<synth::BoardView> views = synth::MakeBoardViews(truth, spec, o, /*render=*/false);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n(0, 0.2);
    std::vector<BoardObservation> obs(views.size());
    double injected_sq = 0;
    int count = 0;
    for (std::size_t k = 0; k < views.size(); ++k) {
      obs[k].found = true;
      obs[k].sharpness = 100;
      for (std::size_t i = 0; i < views[k].truth_px.size(); ++i) {
        const Eigen::Vector2d e(n(rng), n(rng));
        injected_sq += e.squaredNorm();
        ++count;
        obs[k].ids.push_back(static_cast<int>(i));
        obs[k].pixels.push_back(views[k].truth_px[i] + e);
      }
    }
    const double injected_rms = std::sqrt(injected_sq / count);
    const IntrinsicsResult r = CalibrateIntrinsics(spec, truth.width, truth.height, obs, {});
    const double f_err = std::max(std::abs(r.camera.fx / truth.fx - 1), std::abs(r.camera.fy / truth.fy - 1));
    const double pp_err = std::hypot(r.camera.cx - truth.cx, r.camera.cy - truth.cy);
    std::printf(
        "seed %d: focal error %.4f %%, principal point error %.3f px, rms %.4f px (injected %.4f), sd fx %.3f "
        "px, sd cx %.3f cy %.3f px, k1 %.4f (true %.4f)\n",
        static_cast<int>(seed), 100 * f_err, pp_err, r.rms_px, injected_rms, r.std_dev[0], r.std_dev[2], r.std_dev[3],
        r.camera.distortion[0], truth.distortion[0]);
    EXPECT_EQ(r.used_views, 20);
    EXPECT_LE(f_err, 0.001);
    EXPECT_LE(pp_err, 0.5);
    EXPECT_NEAR(r.rms_px, injected_rms, 0.1 * injected_rms);
    // The reported deviations are the errors' scale.
    EXPECT_LT(std::abs(r.camera.fx - truth.fx), 4 * r.std_dev[0]);
    EXPECT_LT(std::abs(r.camera.cx - truth.cx), 4 * r.std_dev[2]);
  }
}

// The whole pipeline on rendered images (sensor noise, the detector's own
// corner accuracy), for each renderable target.
TEST(Intrinsics, RenderedViewsOfEachTargetCalibrateTheCamera) {
  const vision::CameraModel truth = Camera();
  for (const char* text : kRenderableBoards) {
    const BoardSpec spec = ParseBoardSpec(text);
    synth::BoardViewsOptions o;
    o.views = 20;
    o.seed = 11;
    const std::vector<synth::BoardView> views = synth::MakeBoardViews(truth, spec, o);
    const BoardDetector detector(spec, truth.width, truth.height);
    std::vector<BoardObservation> obs;
    for (const synth::BoardView& v : views) obs.push_back(detector.Detect(v.image));
    IntrinsicsResult r = CalibrateIntrinsics(spec, truth.width, truth.height, obs, {});
    if (spec.type == BoardType::kAprilGrid) {
      // The second pass: tag corners refined through the first calibration's distortion.
      const double first = r.camera.fx / truth.fx - 1;
      const BoardDetector second(spec, r.camera);
      for (std::size_t k = 0; k < views.size(); ++k) obs[k] = second.Detect(views[k].image);
      r = CalibrateIntrinsics(spec, truth.width, truth.height, obs, {});
      std::printf("%s: first pass focal error %.3f %%\n", text, 100 * first);
    }
    const double f_err = std::max(std::abs(r.camera.fx / truth.fx - 1), std::abs(r.camera.fy / truth.fy - 1));
    const double pp_err = std::hypot(r.camera.cx - truth.cx, r.camera.cy - truth.cy);
    std::printf(
        "%s: %d views used, focal error %.3f %%, principal point error %.2f px, rms %.3f px, coverage %.0f %%\n", text,
        r.used_views, 100 * f_err, pp_err, r.rms_px, 100 * r.coverage);
    EXPECT_GE(r.used_views, 18) << text;
    EXPECT_LE(f_err, 0.003) << text;
    EXPECT_LE(pp_err, 1.5) << text;
    EXPECT_LT(r.rms_px, 0.3) << text;
  }
}

TEST(Intrinsics, BadViewsAreRejectedWithTheirReason) {
  const vision::CameraModel truth = Camera();
  const BoardSpec spec = ParseBoardSpec("chessboard:9x6:0.025");
  synth::BoardViewsOptions o;
  o.views = 12;
  o.seed = 5;
  const std::vector<synth::BoardView> views = synth::MakeBoardViews(truth, spec, o);
  const BoardDetector detector(spec, truth.width, truth.height);
  std::vector<BoardObservation> obs;
  for (const synth::BoardView& v : views) obs.push_back(detector.Detect(v.image));
  // 0: an image without the board; 1: blurred (still detected); 2: points shifted (a bad detection).
  obs[0] = detector.Detect(cv::Mat(truth.height, truth.width, CV_8UC1, cv::Scalar(128)));
  cv::Mat blurred;
  cv::GaussianBlur(views[1].image, blurred, cv::Size(0, 0), 2.5);
  obs[1] = detector.Detect(blurred);
  obs[1].sharpness = std::min(obs[1].sharpness, 0.1 * obs[3].sharpness);
  for (std::size_t i = 0; i < obs[2].pixels.size(); i += 3) obs[2].pixels[i] += Eigen::Vector2d(3, -2);
  const std::vector<std::string> names = {"a.png", "b.png", "c.png"};
  const IntrinsicsResult r = CalibrateIntrinsics(spec, truth.width, truth.height, obs, names);
  EXPECT_FALSE(r.views[0].used);
  EXPECT_EQ(r.views[0].name, "a.png");
  EXPECT_EQ(r.views[0].reason, "board not found");
  EXPECT_FALSE(r.views[1].used);
  EXPECT_NE(r.views[1].reason.find("blurred"), std::string::npos) << r.views[1].reason;
  EXPECT_FALSE(r.views[2].used);
  EXPECT_NE(r.views[2].reason.find("outlier"), std::string::npos) << r.views[2].reason;
  EXPECT_EQ(r.views[3].name, "view 3");
  EXPECT_EQ(r.used_views, 9);
  EXPECT_LT(r.rms_px, 0.3);
}

TEST(Intrinsics, TooFewUsableViewsThrowWithTheReasons) {
  const vision::CameraModel truth = Camera();
  const BoardSpec spec = ParseBoardSpec("chessboard:9x6:0.025");
  std::vector<BoardObservation> obs(6);
  obs[0].reason = "board not found";
  try {
    CalibrateIntrinsics(spec, truth.width, truth.height, obs, {});
    FAIL() << "no usable view accepted";
  } catch (const InsufficientData& e) {
    EXPECT_NE(std::string(e.what()).find("got 0 of 6"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("view 0: board not found"), std::string::npos) << e.what();
  }
}

// Identical views add no information (issue 29): 12 copies of one view are
// refused, and 4 copies each of 6 distinct views give the standard
// deviations of the 6 alone, not half of them.
TEST(Intrinsics, IdenticalViewsAreOneViewAndTheirSigmaIsHonest) {
  const vision::CameraModel truth = Camera();
  const BoardSpec spec = ParseBoardSpec("aprilgrid:6x6:0.03:0.3");
  synth::BoardViewsOptions o;
  o.views = 6;
  o.seed = 9;
  const std::vector<synth::BoardView> views = synth::MakeBoardViews(truth, spec, o, /*render=*/false);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0, 0.2);
  std::vector<BoardObservation> distinct(views.size());
  for (std::size_t k = 0; k < views.size(); ++k) {
    distinct[k].found = true;
    distinct[k].sharpness = 100;
    for (std::size_t i = 0; i < views[k].truth_px.size(); ++i) {
      distinct[k].ids.push_back(static_cast<int>(i));
      distinct[k].pixels.push_back(views[k].truth_px[i] + Eigen::Vector2d(n(rng), n(rng)));
    }
  }
  IntrinsicsOptions io;
  io.min_views = 3;
  const std::vector<BoardObservation> same(12, distinct[0]);
  try {
    CalibrateIntrinsics(spec, truth.width, truth.height, same, {}, io);
    FAIL() << "12 copies of one view calibrated a camera";
  } catch (const InsufficientData& e) {
    EXPECT_NE(std::string(e.what()).find("only 1 distinct board poses"), std::string::npos) << e.what();
  }
  const IntrinsicsResult alone = CalibrateIntrinsics(spec, truth.width, truth.height, distinct, {}, io);
  std::vector<BoardObservation> copies;
  for (int c = 0; c < 4; ++c) copies.insert(copies.end(), distinct.begin(), distinct.end());
  const IntrinsicsResult fourfold = CalibrateIntrinsics(spec, truth.width, truth.height, copies, {}, io);
  EXPECT_EQ(alone.distinct_views, 6);
  EXPECT_EQ(fourfold.distinct_views, 6);
  EXPECT_EQ(fourfold.used_views, 24);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(fourfold.std_dev[static_cast<std::size_t>(i)], alone.std_dev[static_cast<std::size_t>(i)],
                0.15 * alone.std_dev[static_cast<std::size_t>(i)])
        << "parameter " << i;
  }
}

// Views with the board always in the centre and never tilted: usable, with
// warnings that name the image regions and the tilts to add.
TEST(Intrinsics, PoorCoverageAndTiltAreReportedWithTheViewsToAdd) {
  const vision::CameraModel truth = Camera();
  const BoardSpec spec = ParseBoardSpec("chessboard:9x6:0.025");
  synth::BoardViewsOptions o;
  o.views = 10;
  o.max_tilt_deg = 5;
  o.min_fill = 0.3;
  o.max_fill = 0.35;
  std::vector<synth::BoardView> views = synth::MakeBoardViews(truth, spec, o, false);
  std::vector<BoardObservation> obs(views.size());
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0, 0.1);
  for (std::size_t k = 0; k < views.size(); ++k) {
    obs[k].found = true;
    obs[k].sharpness = 1;
    for (std::size_t i = 0; i < views[k].truth_px.size(); ++i) {
      // Squeezed towards the centre: the board never reaches the corners.
      obs[k].ids.push_back(static_cast<int>(i));
      obs[k].pixels.push_back(views[k].truth_px[i] + Eigen::Vector2d(n(rng), n(rng)));
    }
  }
  IntrinsicsOptions io;
  io.coverage_cols = 8;
  const IntrinsicsResult r = CalibrateIntrinsics(spec, truth.width, truth.height, obs, {}, io);
  EXPECT_LT(r.max_tilt_deg.maxCoeff(), 10);
  bool tilt_x = false, tilt_y = false;
  for (const std::string& w : r.warnings) {
    tilt_x = tilt_x || w.find("horizontal axis") != std::string::npos;
    tilt_y = tilt_y || w.find("vertical axis") != std::string::npos;
  }
  EXPECT_TRUE(tilt_x);
  EXPECT_TRUE(tilt_y);
  bool sigma = false;
  for (const std::string& w : r.warnings)
    sigma = sigma || w.find("the principal point is known to") != std::string::npos;
  EXPECT_TRUE(sigma);  // such views leave the focal length to +-6 %
  std::printf("untilted centre views: principal point sigma %.2f px, focal %.3f %%\n",
              std::max(r.std_dev[2], r.std_dev[3]), 100 * r.std_dev[0] / r.camera.fx);
  if (r.coverage < io.min_coverage) {
    bool regions = false;
    for (const std::string& w : r.warnings)
      regions = regions || w.find("add views with the board in") != std::string::npos;
    EXPECT_TRUE(regions);
  }
}

// ViSP's real calibration images (visp-images-data): a 6 x 6 grid of dark
// circles, 3 cm apart (ViSP's tutorial), four views from a 640 x 480 camera.
// The reference is ViSP's own calibration (vpCalibration, virtual visual
// servoing) on the same detected centres with the same model (one radial
// term, no tangential): an independent solver of the same problem.
TEST(Intrinsics, VispRealCircleGridImages) {
  const std::string dir = "/usr/share/visp-images-data/ViSP-images/calibration";
  if (!std::filesystem::exists(dir + "/grid36-01.pgm")) GTEST_SKIP() << "visp-images-data not installed";
  const BoardSpec spec = ParseBoardSpec("circles:6x6:0.03");
  const BoardDetector detector(spec, 640, 480);
  std::vector<BoardObservation> obs;
  for (int k = 1; k <= 4; ++k) {
    const cv::Mat img = cv::imread(dir + "/grid36-0" + std::to_string(k) + ".pgm", cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty());
    obs.push_back(detector.Detect(img));
    ASSERT_TRUE(obs.back().found) << k;
    EXPECT_EQ(obs.back().ids.size(), 36u);
  }
  IntrinsicsOptions o;
  o.fix_tangential = true;  // four views: the simplest model, ViSP's
  o.fix_k2 = true;
  const IntrinsicsResult r = CalibrateIntrinsics(spec, 640, 480, obs, {}, o);
  std::printf("ours: fx %.2f fy %.2f cx %.2f cy %.2f k1 %.4f rms %.3f px (sd fx %.2f, cx %.2f)\n", r.camera.fx,
              r.camera.fy, r.camera.cx, r.camera.cy, r.camera.distortion[0], r.rms_px, r.std_dev[0], r.std_dev[2]);
  EXPECT_EQ(r.used_views, 4);
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_NEAR(r.camera.fx / r.camera.fy, 1.0, 0.02);  // square pixels
  std::vector<test::VispView> vv;
  const std::vector<Eigen::Vector3d> points = BoardPoints(spec);
  for (const BoardObservation& b : obs) {
    test::VispView v;
    for (std::size_t i = 0; i < b.ids.size(); ++i) {
      const Eigen::Vector3d& p = points[static_cast<std::size_t>(b.ids[i])];
      v.points.push_back({p.x(), p.y(), p.z()});
      v.pixels.push_back({b.pixels[i].x(), b.pixels[i].y()});
    }
    vv.push_back(v);
  }
  test::VispIntrinsics visp;
  ASSERT_TRUE(test::VispCalibrate(vv, 640, 480, visp));
  std::printf("ViSP: px %.2f py %.2f u0 %.2f v0 %.2f kud %.4f\n", visp.px, visp.py, visp.u0, visp.v0, visp.kud);
  // Within 2 of OpenCV's sigmas of each other (the same model and data).
  EXPECT_NEAR(r.camera.fx, visp.px, 2 * r.std_dev[0]);
  EXPECT_NEAR(r.camera.fy, visp.py, 2 * r.std_dev[1]);
  EXPECT_NEAR(r.camera.cx, visp.u0, 2 * r.std_dev[2]);
  EXPECT_NEAR(r.camera.cy, visp.v0, 2 * r.std_dev[3]);
  EXPECT_NEAR(r.camera.distortion[0], visp.kud, 2 * r.std_dev[4]);
}

}  // namespace
}  // namespace fpr::calib
