// Every built-in family through every backend on the same rendered frames:
// same poses, same sensor noise, one marker id per family. A family the
// installed ViSP cannot detect must be refused at creation, not silently miss.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "../support/marker_scenes.h"
#include "fpr/common/config.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/marker.h"
#include "fpr/vision/marker_detector.h"
#include "fpr/vision/marker_pose.h"

namespace fpr::vision {
namespace {

TEST(FamilySweep, EveryFamilyIsDetectedOnTheSameFramesOrRefusedAtCreation) {
  const CameraModel cam = test::ShippedCamera();
  std::vector<Pose> poses;
  std::mt19937 rng(8);
  for (int f = 0; f < 5; ++f) poses.push_back(test::RandomMarkerPose(rng, 0.6 + 0.1 * f, 10.0 * f));
  int families = 0, refused = 0;
  for (const std::string& family : KnownMarkerFamilies()) {
    ++families;
    std::unique_ptr<MarkerDetector> detector;
    try {
      detector = MarkerDetector::Create(family, cam);
    } catch (const ConfigError& e) {
      // Only ViSP's missing big AprilTag families may be refused.
      EXPECT_NE(std::string(e.what()).find("the installed ViSP cannot detect it"), std::string::npos) << e.what();
      std::printf("%-26s refused: %s\n", family.c_str(), e.what());
      ++refused;
      continue;
    }
    const int id = (FamilySize(family) - 1) * 2 / 3;  // an id away from 0
    const MarkerSpec spec{family, id, 0.109, ""};
    synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), spec.size);
    int detected = 0, refined = 0, false_tags = 0;
    double sq = 0, worst_rotation_deg = 0, worst_position_m = 0;
    for (std::size_t f = 0; f < poses.size(); ++f) {
      synth::RenderOptions o;
      o.noise_sigma = 3;
      o.seed = f + 1;
      const auto found = detector->Detect(renderer.Render(poses[f], o));
      const auto truth = renderer.ProjectCorners(poses[f]);
      for (const MarkerDetection& d : found) {
        if (d.id != id) {
          ++false_tags;
          continue;
        }
        ++detected;
        refined += d.refined;
        for (int k = 0; k < 4; ++k) sq += (d.corners[k] - (*truth)[k]).squaredNorm();
        const MarkerPoseResult pose = EstimateMarkerPose(cam, d.corners, spec.size, {}, poses[f]);
        worst_position_m = std::max(worst_position_m, (pose.X_CM.translation() - poses[f].translation()).norm());
        worst_rotation_deg = std::max(worst_rotation_deg, RotationAngleBetween(Eigen::Quaterniond(pose.X_CM.linear()),
                                                                               Eigen::Quaterniond(poses[f].linear())) *
                                                              180 / std::numbers::pi);
      }
    }
    const double rms = std::sqrt(sq / std::max(1, 4 * detected));
    std::printf("%-26s detected %d/%zu refined %d false %d corner RMS %.3f px worst pose error %.1f mm %.2f deg\n",
                family.c_str(), detected, poses.size(), refined, false_tags, rms, 1e3 * worst_position_m,
                worst_rotation_deg);
    EXPECT_EQ(detected, static_cast<int>(poses.size())) << family;
    if (HasWhiteSurroundedBorder(family)) {
      // Families our edge refinement measures meet the corner target.
      EXPECT_EQ(refined, detected) << family;
      EXPECT_EQ(false_tags, 0) << family;  // unconfirmed candidates are dropped
      EXPECT_LE(rms, 0.15) << family;
      EXPECT_LT(worst_position_m, 0.005) << family;
      EXPECT_LT(worst_rotation_deg, 1.0) << family;
    } else {
      // The others (no white-surrounded square) keep the backend's corners,
      // and false tags cannot be screened out by their edges (docs/vision.md).
      EXPECT_LE(rms, 0.5) << family;
      EXPECT_LE(false_tags, 2) << family;
    }
  }
  EXPECT_EQ(families, 31);
  EXPECT_LE(refused, 4);  // tagStandard41h12, tagStandard52h13, tagCustom48h12, tagCircle49h12
}

}  // namespace
}  // namespace fpr::vision
