// MarkerTracker frame after frame: the region of the last corners first, the
// whole frame only when needed; only the marker's own id; only trusted poses
// out; its counters say what it did. The renderer gives the truth.
#include "fpr/vision/marker_tracker.h"

#include <gtest/gtest.h>

#include "../support/marker_scenes.h"
#include "fpr/common/config.h"
#include "fpr/synth/marker_renderer.h"

namespace fpr::vision {
namespace {

struct Scene {
  CameraModel camera = test::ShippedCamera();
  MarkerSpec spec{"tag36h11", 5, 0.109, ""};
  synth::MarkerRenderer renderer{camera, MakeMarkerBitmap(spec), spec.size};
  // The marker 0.6 m ahead facing the camera (its z towards it), tilted 15
  // degrees, sliding sideways 5 mm per frame.
  Pose At(int frame) const {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(0.26, Eigen::Vector3d::UnitY()));
    return PoseFromPositionQuaternion(Eigen::Vector3d(-0.05 + 0.005 * frame, 0.02, 0.6), q);
  }
  cv::Mat Frame(int frame) const {
    synth::RenderOptions o;
    o.noise_sigma = 2.0;
    o.seed = static_cast<std::uint64_t>(frame + 1);
    return renderer.Render(At(frame), o);
  }
};

TEST(MarkerTracker, FollowsTheMarkerInItsRegionAfterOneFullSearch) {
  const Scene s;
  MarkerTracker tracker(s.camera, s.spec);
  for (int f = 0; f < 10; ++f) {
    const std::optional<MarkerObservation> o = tracker.Process(s.Frame(f));
    ASSERT_TRUE(o) << "frame " << f;
    EXPECT_LT((o->X_CM.translation() - s.At(f).translation()).norm(), 0.005) << "frame " << f;
    EXPECT_LT(RotationAngleBetween(Eigen::Quaterniond(o->X_CM.linear()), Eigen::Quaterniond(s.At(f).linear())),
              1.0 * M_PI / 180)
        << "frame " << f;
    EXPECT_GT(o->covariance.trace(), 0) << "frame " << f;
  }
  EXPECT_EQ(tracker.counters().frames, 10);
  EXPECT_EQ(tracker.counters().found, 10);
  EXPECT_EQ(tracker.counters().trusted, 10);
  EXPECT_EQ(tracker.counters().full_frame, 1);
}

TEST(MarkerTracker, AFrameWithoutTheMarkerSendsTheNextSearchToTheWholeFrame) {
  const Scene s;
  MarkerTracker tracker(s.camera, s.spec);
  ASSERT_TRUE(tracker.Process(s.Frame(0)));
  const cv::Mat blank(s.camera.height, s.camera.width, CV_8UC1, cv::Scalar(150));
  EXPECT_FALSE(tracker.Process(blank));
  const long full_before = tracker.counters().full_frame;
  ASSERT_TRUE(tracker.Process(s.Frame(2)));
  EXPECT_EQ(tracker.counters().full_frame, full_before + 1);
  EXPECT_EQ(tracker.counters().frames, 3);
  EXPECT_EQ(tracker.counters().found, 2);
  // Reset forgets the corners: one more full search.
  tracker.Reset();
  ASSERT_TRUE(tracker.Process(s.Frame(3)));
  EXPECT_EQ(tracker.counters().full_frame, full_before + 2);
}

TEST(MarkerTracker, AnotherMarkerIsNotTheMarker) {
  const Scene s;
  MarkerSpec other = s.spec;
  other.id = 6;
  const synth::MarkerRenderer renderer(s.camera, MakeMarkerBitmap(other), other.size);
  MarkerTracker tracker(s.camera, s.spec);
  EXPECT_FALSE(tracker.Process(renderer.Render(s.At(0))));
  EXPECT_EQ(tracker.counters().found, 0);
  EXPECT_EQ(tracker.counters().trusted, 0);
}

TEST(MarkerTracker, AnUnknownFamilyIsAConfigError) {
  MarkerSpec bad{"tag99h99", 0, 0.1, ""};
  EXPECT_THROW(MarkerTracker(test::ShippedCamera(), bad), ConfigError);
}

}  // namespace
}  // namespace fpr::vision
