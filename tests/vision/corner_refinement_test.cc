// RefineMarkerCorners on its own, against the renderer's exact projection of
// the black square (tests/synth/marker_renderer_test.cc checks that
// geometry): from corners a pixel or more off, as a detector's can be, to
// the true corners; and nothing made up where there is no edge.
#include "fpr/vision/corner_refinement.h"

#include <gtest/gtest.h>

#include <random>

#include "../support/marker_scenes.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/marker.h"

namespace fpr::vision {
namespace {

constexpr int kTag36h11Modules = 8;  // the black square, in modules

double RmsError(const MarkerCorners& got, const std::array<Eigen::Vector2d, 4>& truth) {
  double sq = 0;
  for (int j = 0; j < 4; ++j) sq += (got[j] - truth[static_cast<std::size_t>(j)]).squaredNorm();
  return std::sqrt(sq / 4);
}

TEST(CornerRefinement, MovesCornersAPixelOffOntoTheTrueProjection) {
  const CameraModel camera = test::ShippedCamera();
  const MarkerSpec spec{"tag36h11", 3, 0.109, ""};
  const synth::MarkerRenderer renderer(camera, MakeMarkerBitmap(spec), spec.size);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> off(-1.2, 1.2);
  double before_sq = 0, after_sq = 0;
  const int frames = 20;
  for (int f = 0; f < frames; ++f) {
    const Pose X_CM = test::RandomMarkerPose(rng, 0.6, 30);
    synth::RenderOptions o;
    o.noise_sigma = 2.0;
    o.seed = static_cast<std::uint64_t>(f + 1);
    const cv::Mat image = renderer.Render(X_CM, o);
    const auto truth = renderer.ProjectCorners(X_CM);
    ASSERT_TRUE(truth);
    MarkerCorners start;
    for (int j = 0; j < 4; ++j) start[j] = (*truth)[static_cast<std::size_t>(j)] + Eigen::Vector2d(off(rng), off(rng));
    const CornerRefinementResult r = RefineMarkerCorners(image, camera, start, kTag36h11Modules);
    ASSERT_TRUE(r.ok) << "frame " << f;
    EXPECT_GT(r.edge_points, 4 * 12) << "frame " << f;
    EXPECT_LT(r.edge_rms_px, 0.5) << "frame " << f;
    const double before = RmsError(start, *truth), after = RmsError(r.corners, *truth);
    EXPECT_LT(after, 0.15) << "frame " << f << ": " << before << " px before";
    before_sq += before * before;
    after_sq += after * after;
  }
  std::printf("corners %.3f px RMS before, %.3f px after (%d frames, 0.6 m, 2 grey levels of noise)\n",
              std::sqrt(before_sq / frames), std::sqrt(after_sq / frames), frames);
}

TEST(CornerRefinement, WithoutEdgesItFailsAndLeavesTheCornersAsGiven) {
  const CameraModel camera = test::ShippedCamera();
  const cv::Mat blank(camera.height, camera.width, CV_8UC1, cv::Scalar(128));
  const MarkerCorners start = {Eigen::Vector2d(300, 200), Eigen::Vector2d(360, 200), Eigen::Vector2d(360, 260),
                               Eigen::Vector2d(300, 260)};
  const CornerRefinementResult r = RefineMarkerCorners(blank, camera, start, kTag36h11Modules);
  EXPECT_FALSE(r.ok);
  for (int j = 0; j < 4; ++j) EXPECT_EQ(r.corners[j], start[j]);
}

}  // namespace
}  // namespace fpr::vision
