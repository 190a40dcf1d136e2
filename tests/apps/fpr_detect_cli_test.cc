// fpr-detect as a user runs it, on images from the synthetic camera.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "../support/command.h"
#include "fpr/sim/marker_renderer.h"
#include "fpr/vision/camera_io.h"

namespace {

using fpr::test::CommandResult;
using fpr::test::TempPath;

CommandResult RunDetect(const std::string& args) { return fpr::test::RunTool("fpr-detect", args); }

const std::string kCamera = std::string(FPR_SOURCE_DIR) + "/data/cameras/rpi-v2-640x480.yaml";

fpr::Pose TruePose() {
  fpr::Pose X = fpr::Pose::Identity();
  X.linear() =
      (Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.05, -0.02, 0.9);
  return X;
}

std::string RenderedImage(const std::string& family, int id) {
  const fpr::vision::CameraModel cam = fpr::vision::LoadCameraInfoYaml(kCamera);
  fpr::sim::MarkerRenderer renderer(cam, fpr::vision::MakeMarkerBitmap({family, id, 0.109, ""}), 0.109);
  fpr::sim::RenderOptions o;
  o.noise_sigma = 2;
  const std::string path = TempPath(std::to_string(id) + ".png");
  cv::imwrite(path, renderer.Render(TruePose(), o));
  return path;
}

TEST(FprDetectCli, JsonPoseMatchesTheRenderedTruth) {
  for (const char* family : {"tag36h11", "aruco:DICT_6X6_250"}) {
    const std::string image = RenderedImage(family, 5);
    const CommandResult r = RunDetect("--camera " + kCamera + " --marker " + family + " --size 0.109 --json " + image);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j.size(), 1u);
    ASSERT_EQ(j[0]["detections"].size(), 1u);
    const auto& d = j[0]["detections"][0];
    EXPECT_EQ(d["id"], 5);
    EXPECT_EQ(d["corners"].size(), 4u);
    const Eigen::Vector3d p(d["X_CM"]["p"][0], d["X_CM"]["p"][1], d["X_CM"]["p"][2]);
    const Eigen::Quaterniond q(d["X_CM"]["q"][0], d["X_CM"]["q"][1], d["X_CM"]["q"][2], d["X_CM"]["q"][3]);
    EXPECT_LT((p - TruePose().translation()).norm(), 0.003) << family;
    EXPECT_LT(q.angularDistance(Eigen::Quaterniond(TruePose().linear())), 0.01) << family;
    EXPECT_EQ(d["reprojection_rms_px"].size(), 2u);
    EXPECT_TRUE(d.contains("ambiguous"));
    EXPECT_GE(j[0]["time_ms"].get<double>(), 0.0);
  }
}

TEST(FprDetectCli, BadImagesAreOneLineErrorsAndTheOthersAreStillProcessed) {
  const std::string good = RenderedImage("tag36h11", 2);
  const std::string empty = TempPath("empty.png");
  std::ofstream(empty).close();
  const std::string small = TempPath("small.png");
  cv::imwrite(small, cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)));
  const CommandResult r = RunDetect("--camera " + kCamera + " --marker tag36h11 --size 0.109 --json /no/such.png " +
                                    empty + " " + small + " " + good);
  EXPECT_EQ(r.exit_code, 1);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 4u);
  EXPECT_TRUE(j[0].contains("error"));
  EXPECT_TRUE(j[1].contains("error"));
  EXPECT_NE(j[2]["error"].get<std::string>().find("320x240"), std::string::npos);
  EXPECT_EQ(j[3]["detections"].size(), 1u);  // the good one after the bad ones
  // One line per bad image on stderr, each naming its file.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 3) << r.err;
  EXPECT_NE(r.err.find("/no/such.png"), std::string::npos);
}

TEST(FprDetectCli, BadCameraOrFamilyFailsBeforeAnyImage) {
  const std::string good = RenderedImage("tag36h11", 1);
  const CommandResult cam = RunDetect("--camera /no/cam.yaml --marker tag36h11 --size 0.1 " + good);
  EXPECT_NE(cam.exit_code, 0);
  EXPECT_NE(cam.err.find("/no/cam.yaml"), std::string::npos);
  const CommandResult fam = RunDetect("--camera " + kCamera + " --marker tag99h99 --size 0.1 " + good);
  EXPECT_NE(fam.exit_code, 0);
  EXPECT_NE(fam.err.find("unknown marker family 'tag99h99'"), std::string::npos) << fam.err;
  const CommandResult size = RunDetect("--camera " + kCamera + " --marker tag36h11 --size -1 " + good);
  EXPECT_NE(size.exit_code, 0);
}

}  // namespace
