// Calibration boards: the text forms, the geometry of their points, and
// their printed patterns checked against the detector on the synthetic
// camera (the detected points against the exact projection of BoardPoints).
#include "fpr/vision/board.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "../calib/calib_test_data.h"
#include "fpr/common/config.h"
#include "fpr/synth/calibration_data.h"

namespace fpr::vision {
namespace {

using calib::test_data::Camera;
using calib::test_data::kRenderableBoards;

TEST(Board, ParsesTheFormsAndRefusesBadOnesNamingTheField) {
  const BoardSpec c = ParseBoardSpec("chessboard:9x6:0.025");
  EXPECT_EQ(c.type, BoardType::kChessboard);
  EXPECT_EQ(c.cols, 9);
  EXPECT_EQ(c.rows, 6);
  EXPECT_DOUBLE_EQ(c.square, 0.025);
  EXPECT_EQ(c.PointCount(), 54);
  const BoardSpec ch = ParseBoardSpec("charuco:7x5:0.04:0.03");
  EXPECT_EQ(ch.dictionary, "DICT_4X4_50");
  EXPECT_EQ(ch.PointCount(), 24);
  const BoardSpec a = ParseBoardSpec("aprilgrid:6x6:0.03:0.3");
  EXPECT_EQ(a.dictionary, "tag36h11");
  EXPECT_EQ(a.PointCount(), 144);
  EXPECT_EQ(BoardPoints(a).size(), 144u);
  // Kalibr's layout: tag 1 right of tag 0, tag 6 above it.
  EXPECT_NEAR(BoardPoints(a)[4 * 1 + 3].x(), 0.039, 1e-12);
  EXPECT_NEAR(BoardPoints(a)[4 * 6 + 3].y(), 0.039, 1e-12);
  for (const char* bad : {"chessboard:9x6", "chessboard:9y6:0.02", "chessboard:9x6:-1", "charuco:7x5:0.04:0.05",
                          "charuco:7x5:0.04:0.03:DICT_9X9", "aprilgrid:6x6:0.03:0.3:aruco:DICT_4X4_50",
                          "hexagons:3x3:1", "chessboard:6x6:0.02"}) {
    try {
      ParseBoardSpec(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

// The printed pattern, the points' geometry and the detector agree: the
// points detected in a rendered view lie on the exact projections of
// BoardPoints at the true pose.
TEST(Board, DetectedPointsMatchTheTrueProjectionForEachTarget) {
  const vision::CameraModel camera = Camera();
  for (const char* text : kRenderableBoards) {
    const BoardSpec spec = ParseBoardSpec(text);
    synth::BoardViewsOptions o;
    o.views = 3;
    o.max_tilt_deg = 25;
    o.min_fill = 0.4;  // the whole board in view: ChArUco's edge markers decoded
    o.max_fill = 0.7;
    const std::vector<synth::BoardView> views = synth::MakeBoardViews(camera, spec, o);
    const BoardDetector detector(spec, camera.width, camera.height);
    for (const synth::BoardView& v : views) {
      const BoardObservation obs = detector.Detect(v.image);
      ASSERT_TRUE(obs.found) << text << ": " << obs.reason;
      // ChArUco corners next to an undecoded marker are left out by design.
      EXPECT_GE(static_cast<int>(obs.ids.size()), spec.PointCount() * 8 / 10) << text;
      // A chessboard's detection may start from either end (a 180 degree
      // turn of a board is the same board): take the order that fits.
      double best = 1e9;
      for (bool reversed : {false, true}) {
        if (reversed && spec.type != BoardType::kChessboard) continue;
        double worst = 0;
        for (std::size_t i = 0; i < obs.ids.size(); ++i) {
          const int id = reversed ? spec.PointCount() - 1 - obs.ids[i] : obs.ids[i];
          worst = std::max(worst, (obs.pixels[i] - v.truth_px[static_cast<std::size_t>(id)]).norm());
        }
        best = std::min(best, worst);
      }
      EXPECT_LT(best, 0.35) << text;
      EXPECT_GT(obs.sharpness, 0) << text;
    }
  }
}

}  // namespace
}  // namespace fpr::vision
