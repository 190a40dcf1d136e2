// Synthetic marker sequences: the motion stays inside its stated bounds, and a
// written dataset gives back the rendered frames and, through eq. 14, the
// exact X_CM of every frame.
#include "fpr/synth/marker_sequence.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "../support/command.h"
#include "../support/marker_scenes.h"
#include "fpr/io/sequence.h"

namespace fpr::synth {
namespace {

TEST(MarkerSequence, MotionStaysWithinItsBounds) {
  MarkerSequenceOptions o;
  o.seed = 9;
  const MarkerSequence s(test::ShippedCamera(), o);
  double min_d = 1e9, max_d = 0, max_tilt = 0;
  for (int i = 0; i < 2000; ++i) {
    const Pose X = s.PoseAt(0.05 * i);
    min_d = std::min(min_d, X.translation().z());
    max_d = std::max(max_d, X.translation().z());
    // Tilt: angle between the marker normal z_M and the direction to the camera (-z_C).
    const double tilt = std::acos(-X.linear().col(2).z()) * 180 / std::numbers::pi;
    max_tilt = std::max(max_tilt, tilt);
  }
  EXPECT_GE(min_d, 0.8 - 1e-9);
  EXPECT_LE(max_d, 1.2 + 1e-9);
  EXPECT_LT(min_d, 0.85);  // the range is used, not just its middle
  EXPECT_GT(max_d, 1.15);
  EXPECT_LE(max_tilt, 50.0 + 1e-9);
  EXPECT_GT(max_tilt, 45.0);
}

TEST(MarkerSequence, WrittenDatasetGivesBackFramesAndTheExactPose) {
  const std::string dir = fpr::test::FreshPath("marker_sequence");
  MarkerSequenceOptions o;
  o.frames = 12;
  o.seed = 3;
  const vision::CameraModel cam = test::ShippedCamera();
  const int in_view = WriteMarkerSequence(cam, o, dir);
  EXPECT_EQ(in_view, 12);
  const io::SequenceDataset d = io::SequenceDataset::Open(dir);
  EXPECT_EQ(d.meta().marker.family, o.marker.family);
  ASSERT_EQ(d.frames().size(), 12u);
  ASSERT_EQ(d.groundtruth().size(), 12u);
  const MarkerSequence s(cam, o);
  for (int i = 0; i < 12; i += 5) {
    const MarkerFrame f = s.Frame(i);
    EXPECT_EQ(d.frames()[static_cast<std::size_t>(i)].t_ns, f.t_ns);
    const cv::Mat stored = cv::imread(d.ImagePath(d.frames()[static_cast<std::size_t>(i)]), cv::IMREAD_GRAYSCALE);
    EXPECT_EQ(cv::norm(stored, f.image, cv::NORM_INF), 0.0);  // PNG is lossless
    EXPECT_LT((d.CameraToMarkerAt(f.t_ns)->matrix() - f.X_CM.matrix()).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace fpr::synth
