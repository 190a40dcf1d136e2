// Partial occlusion and a marker leaving the frame: the pipeline must report
// nothing, or a flagged detection, but never a confident wrong pose.
//
// "Flagged": the corner refinement did not confirm the edges (refined false)
// or the pose is not Trusted() (ambiguous, or a poor fit of the corners).
// "Wrong": more than 1 cm or 2 degrees from the truth. Every wrong pose must
// be flagged; the Mahalanobis distance of the error under the pose's own
// covariance is printed to show how overconfident it would have been.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "../support/marker_scenes.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/marker.h"
#include "fpr/vision/marker_detector.h"
#include "fpr/vision/marker_pose.h"

namespace fpr::vision {
namespace {

struct Outcome {
  int frames = 0, missed = 0, flagged = 0, right = 0, unflagged_wrong = 0;
};

void Classify(const MarkerDetector& detector, const CameraModel& cam, const Pose& X, const cv::Mat& img, int id,
              double size, Outcome& out) {
  ++out.frames;
  const MarkerDetection* d = nullptr;
  const auto found = detector.Detect(img);
  for (const auto& f : found) {
    if (f.id == id) d = &f;
  }
  if (!d) {
    ++out.missed;
    return;
  }
  const MarkerPoseResult pose = EstimateMarkerPose(cam, d->corners, size);
  if (!d->refined || !pose.Trusted()) {
    ++out.flagged;
    return;
  }
  Eigen::Matrix<double, 6, 1> delta;
  delta.head<3>() = QuaternionLog(Eigen::Quaterniond(pose.X_CM.linear().transpose() * X.linear()));
  delta.tail<3>() = X.translation() - pose.X_CM.translation();
  const double mahalanobis = delta.dot(pose.covariance.ldlt().solve(delta));
  const bool wrong = delta.tail<3>().norm() > 0.01 || delta.head<3>().norm() > 2 * std::numbers::pi / 180;
  if (wrong) {
    std::printf("  wrong: %.1f mm %.2f deg, mahalanobis %.1f, edge rms %.3f px, reprojection %.3f/%.3f px\n",
                1e3 * delta.tail<3>().norm(), delta.head<3>().norm() * 180 / std::numbers::pi, mahalanobis,
                d->edge_rms_px, pose.solutions[0].reprojection_rms_px, pose.solutions[1].reprojection_rms_px);
  }
  ++(wrong ? out.unflagged_wrong : out.right);
}

std::vector<Eigen::Vector2d> ProjectPolygon(const CameraModel& cam, const Pose& X,
                                            const std::vector<Eigen::Vector2d>& m) {
  std::vector<Eigen::Vector2d> px;
  for (const auto& q : m) {
    if (const auto p = cam.Project(X * Eigen::Vector3d(q.x(), q.y(), 0))) px.push_back(*p);
  }
  return px;
}

void Print(const char* what, const Outcome& o) {
  std::printf("%-40s frames %3d: missed %3d flagged %3d right %3d UNFLAGGED WRONG %d\n", what, o.frames, o.missed,
              o.flagged, o.right, o.unflagged_wrong);
}

class Occlusion : public testing::TestWithParam<const char*> {};

TEST_P(Occlusion, AQuarterOfTheMarkerHiddenNeverGivesAnUnflaggedWrongPose) {
  const std::string family = GetParam();
  const CameraModel cam = test::ShippedCamera();
  const double s = 0.109, h = s / 2;
  const MarkerSpec spec{family, 5, s, ""};
  synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), s);
  const auto detector = MarkerDetector::Create(family, cam);
  // Occluders of a quarter of the black square's area, in M: a corner square,
  // a band along a side, the centre, a band across, and a triangle over a corner.
  const double q = h / 2;
  const std::vector<std::pair<const char*, std::vector<Eigen::Vector2d>>> occluders = {
      {"corner quarter", {{0, 0}, {h + 0.01, 0}, {h + 0.01, h + 0.01}, {0, h + 0.01}}},
      {"side band", {{-h - 0.01, h - s / 4}, {h + 0.01, h - s / 4}, {h + 0.01, h + 0.01}, {-h - 0.01, h + 0.01}}},
      {"centre", {{-q, -q}, {q, -q}, {q, q}, {-q, q}}},
      {"band across", {{-h - 0.01, -s / 8}, {h + 0.01, -s / 8}, {h + 0.01, s / 8}, {-h - 0.01, s / 8}}},
      {"corner triangle", {{h + 0.01, h + 0.01}, {-0.01 * s, h + 0.01}, {h + 0.01, -0.01 * s}}},
  };
  std::mt19937 rng(17);
  Outcome total;
  for (const auto& [name, polygon] : occluders) {
    Outcome o;
    for (int f = 0; f < 16; ++f) {
      const Pose X = test::RandomMarkerPose(rng, 0.9, 40);
      // The occluder turned by a random quarter turn, so every side is hit.
      const Eigen::Rotation2Dd turn(std::numbers::pi / 2 * (f % 4));
      std::vector<Eigen::Vector2d> turned;
      for (const auto& p : polygon) turned.push_back(turn * p);
      synth::RenderOptions r;
      r.noise_sigma = 3;
      r.seed = static_cast<unsigned>(f);
      r.occluder = ProjectPolygon(cam, X, turned);
      r.occluder_level = f % 2 ? 20.0 : 200.0;  // dark and bright occluders
      Classify(*detector, cam, X, renderer.Render(X, r), spec.id, s, o);
    }
    Print((family + " " + name).c_str(), o);
    total.frames += o.frames;
    total.unflagged_wrong += o.unflagged_wrong;
  }
  EXPECT_EQ(total.frames, 80);
  EXPECT_EQ(total.unflagged_wrong, 0);
}

INSTANTIATE_TEST_SUITE_P(Families, Occlusion,
                         testing::Values("aruco:ARUCO_MIP_36h12", "aruco:DICT_6X6_250", "tag36h11", "tag25h9"),
                         [](const testing::TestParamInfo<const char*>& p) {
                           std::string n = p.param;
                           for (char& c : n) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return n;
                         });

TEST(LeavingTheFrame, AMarkerSlidingOutIsLostCleanlyNeverWrongUnflagged) {
  const CameraModel cam = test::ShippedCamera();
  for (const char* family : {"aruco:ARUCO_MIP_36h12", "tag36h11"}) {
    const MarkerSpec spec{family, 2, 0.109, ""};
    synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), spec.size);
    const auto detector = MarkerDetector::Create(family, cam);
    Outcome o;
    int fully_visible_detected = 0, fully_visible = 0;
    // Slide right across the image border, from fully in to fully out.
    for (int f = 0; f <= 40; ++f) {
      Pose X = Pose::Identity();
      X.linear() = (Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
                    Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()))
                       .toRotationMatrix();
      X.translation() = Eigen::Vector3d(0.40 + 0.006 * f, 0.02, 0.9);
      synth::RenderOptions r;
      r.noise_sigma = 3;
      r.seed = static_cast<unsigned>(f);
      const auto corners = renderer.ProjectCorners(X);
      bool inside = true;
      for (const auto& c : *corners) inside = inside && c.x() < cam.width - 3;
      const int before = o.right;
      Classify(*detector, cam, X, renderer.Render(X, r), spec.id, spec.size, o);
      if (inside) {
        ++fully_visible;
        fully_visible_detected += o.right - before;
      }
    }
    Print((std::string(family) + " leaving the frame").c_str(), o);
    EXPECT_EQ(o.unflagged_wrong, 0) << family;
    EXPECT_GT(fully_visible, 5);
    EXPECT_EQ(fully_visible_detected, fully_visible) << family;  // found while wholly in view
    EXPECT_GT(o.missed, 10) << family;                           // and lost once out
  }
}

}  // namespace
}  // namespace fpr::vision
