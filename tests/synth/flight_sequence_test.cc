// A synthetic flight sequence read back as a user's dataset: what the summary
// counts is what the files hold, the marker and X_PM are the robot file's,
// and every frame shows the marker where the ground truth says it is (the
// marker tracker's pose against X_CM = X_CB X_BP X_PM at the frame's stamp).
#include "fpr/synth/flight_sequence.h"

#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include "../support/command.h"
#include "../support/marker_scenes.h"
#include "fpr/io/sequence.h"
#include "fpr/vision/marker_tracker.h"

namespace fpr::synth {
namespace {

const std::string kRobot = std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml";

TEST(FlightSequence, TheMarkerAndItsPoseInThePlatformAreTheRobotFiles) {
  const model::RobotDescription robot = model::LoadRobotDescription(kRobot);
  const vision::MarkerSpec m = MarkerSpecOf(robot);
  EXPECT_EQ(m.family, robot.marker.family);
  EXPECT_EQ(m.id, robot.marker.id);
  EXPECT_EQ(m.size, robot.marker.size);
  for (int leg = 0; leg < 3; ++leg) {
    const io::Extrinsics e = FlightExtrinsics(robot, leg);
    EXPECT_TRUE(e.X_PM.isApprox(robot.marker.X_PM, 1e-15)) << "leg " << leg;
  }
}

TEST(FlightSequence, WhatItWritesIsWhatTheDatasetHoldsAndTheImagesAgreeWithTheTruth) {
  const std::string dir = test::FreshPath("flight_sequence");
  FlightSequenceOptions o;
  o.duration_s = 2.0;
  o.leg = 1;
  o.missing_fraction = 0;
  o.false_fraction = 0;
  o.seed = 5;
  const vision::CameraModel camera = test::ShippedCamera();
  const FlightSequenceSummary s = WriteFlightSequence(camera, kRobot, o, dir);
  EXPECT_EQ(s.frames, 40);
  EXPECT_EQ(s.imu_samples, 500);
  EXPECT_EQ(s.hidden + s.false_pose, 0);

  const io::SequenceDataset d = io::SequenceDataset::Open(dir);
  ASSERT_EQ(static_cast<int>(d.frames().size()), s.frames);
  EXPECT_EQ(static_cast<int>(d.imu().size()), s.imu_samples);
  ASSERT_TRUE(d.extrinsics());
  const model::RobotDescription robot = model::LoadRobotDescription(kRobot);
  EXPECT_TRUE(d.extrinsics()->X_PM.isApprox(robot.marker.X_PM, 1e-12));
  EXPECT_TRUE(std::filesystem::exists(d.robot_file())) << d.robot_file();

  vision::MarkerTracker tracker(d.camera(), MarkerSpecOf(robot));
  int agree = 0;
  double worst_mm = 0, worst_deg = 0, sq_mm = 0, sq_deg = 0;
  for (const io::SequenceFrame& f : d.frames()) {
    const cv::Mat gray = cv::imread(d.ImagePath(f), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(gray.empty()) << d.ImagePath(f);
    const std::optional<Pose> truth = d.CameraToMarkerAt(f.t_ns);
    ASSERT_TRUE(truth) << f.file;
    const auto seen = tracker.Process(gray);
    if (!seen) continue;
    const double mm = 1e3 * (seen->X_CM.translation() - truth->translation()).norm();
    const double deg =
        RotationAngleBetween(Eigen::Quaterniond(seen->X_CM.linear()), Eigen::Quaterniond(truth->linear())) * 180 / M_PI;
    // Each frame within its noise's tail (the depth's is a few millimetres).
    EXPECT_LT(mm, 10.0) << f.file;
    EXPECT_LT(deg, 0.75) << f.file;
    agree += mm < 10.0 && deg < 0.75;
    worst_mm = std::max(worst_mm, mm);
    worst_deg = std::max(worst_deg, deg);
    sq_mm += mm * mm;
    sq_deg += deg * deg;
  }
  const double rms_mm = std::sqrt(sq_mm / std::max(1, agree)), rms_deg = std::sqrt(sq_deg / std::max(1, agree));
  std::printf("%d of %d frames agree with the truth; RMS %.2f mm, %.3f deg, worst %.1f mm, %.2f deg\n", agree,
              s.in_view, rms_mm, rms_deg, worst_mm, worst_deg);
  // Measured 1.4 mm and 0.14 degree; the truth taken 10 ms off the frames'
  // stamps gives 5.0 mm and 0.31 degree (the attitude loop and the vibration
  // move the camera), 20 ms 9.7 mm and 0.57 degree.
  EXPECT_LT(rms_mm, 3.0);
  EXPECT_LT(rms_deg, 0.2);
  EXPECT_GE(agree, s.in_view - 2) << "of " << s.in_view << " frames with the marker in view";
}

TEST(FlightSequence, AnUnknownPresetIsAConfigError) {
  EXPECT_THROW(FlightSequenceOptions::Preset("paper_like"), ConfigError);
  EXPECT_NO_THROW(FlightSequenceOptions::Preset("low-light"));
}

}  // namespace
}  // namespace fpr::synth
