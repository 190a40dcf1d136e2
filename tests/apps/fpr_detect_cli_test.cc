// fpr-detect as a user runs it, on images from the synthetic camera.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "../support/command.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/synth/marker_sequence.h"
#include "fpr/io/camera_io.h"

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
  const fpr::vision::CameraModel cam = fpr::io::LoadCameraInfoYaml(kCamera);
  fpr::synth::MarkerRenderer renderer(cam, fpr::vision::MakeMarkerBitmap({family, id, 0.109, ""}), 0.109);
  fpr::synth::RenderOptions o;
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

TEST(FprDetectCli, SequenceGivesPerFrameErrorsAgainstItsGroundTruth) {
  const std::string dir = fpr::test::FreshPath("cli_sequence");
  fpr::synth::MarkerSequenceOptions o;
  o.frames = 8;
  o.seed = 21;
  ASSERT_EQ(fpr::synth::WriteMarkerSequence(fpr::io::LoadCameraInfoYaml(kCamera), o, dir), 8);
  // Camera, marker and size come from the dataset.
  const CommandResult r = RunDetect("--sequence " + dir + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 8u);
  for (const auto& frame : j) {
    ASSERT_EQ(frame["detections"].size(), 1u) << frame.dump();
    EXPECT_TRUE(frame.contains("truth_X_CM"));
    const auto& err = frame["detections"][0]["error"];
    EXPECT_LT(err["position_m"].get<double>(), 0.02);
    EXPECT_LT(err["rotation_deg"].get<double>(), 3.0);
  }
  EXPECT_EQ(j[1]["t_ns"].get<long long>(), 50'000'000);
  // Text mode ends with a summary.
  const CommandResult text = RunDetect("--sequence " + dir + " --track");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("marker in 8 of 8 frames; median error"), std::string::npos) << text.out;
  // Inputs are exclusive; a missing sequence is a one-line error.
  EXPECT_NE(RunDetect("--sequence " + dir + " --folder " + dir).exit_code, 0);
  const CommandResult missing = RunDetect("--sequence /no/such/sequence");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("/no/such/sequence"), std::string::npos);
  EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1);
}

TEST(FprSynthSequenceCli, WritesASequenceThatFprDetectReads) {
  const std::string dir = fpr::test::FreshPath("synth_cli");
  const std::string args = "--out " + dir + " --camera " + kCamera + " --frames 5 --marker tag36h11 --id 3 --seed 4";
  const CommandResult w = fpr::test::RunTool("fpr-synth-sequence", args);
  ASSERT_EQ(w.exit_code, 0) << w.err;
  EXPECT_NE(w.out.find("5 frames of tag36h11 id 3"), std::string::npos) << w.out;
  const CommandResult r = RunDetect("--sequence " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("marker in 5 of 5 frames"), std::string::npos) << r.out;
  // Never over an existing sequence; contradictory options are one-line errors.
  const CommandResult again = fpr::test::RunTool("fpr-synth-sequence", args);
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("already holds a sequence"), std::string::npos) << again.err;
  const CommandResult range = fpr::test::RunTool(
      "fpr-synth-sequence", "--out " + dir + "_2 --camera " + kCamera + " --min-distance 2 --max-distance 1");
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_NE(range.err.find("--min-distance"), std::string::npos) << range.err;
  const CommandResult id =
      fpr::test::RunTool("fpr-synth-sequence", "--out " + dir + "_3 --camera " + kCamera + " --marker tag16h5 --id 99");
  EXPECT_EQ(id.exit_code, 2);
  EXPECT_NE(id.err.find("marker id 99 is outside family tag16h5"), std::string::npos) << id.err;
}

TEST(FprDetectCli, DictionaryFileAndThePapersMarker) {
  const std::string image = RenderedImage("aruco:ARUCO_MIP_36h12", 17);
  const std::string base = "--camera " + kCamera + " --size 0.109 --json ";
  const CommandResult builtin = RunDetect(base + "--marker aruco:ARUCO_MIP_36h12 " + image);
  ASSERT_EQ(builtin.exit_code, 0) << builtin.err;
  EXPECT_EQ(nlohmann::json::parse(builtin.out)[0]["detections"][0]["id"], 17);
  const CommandResult file =
      RunDetect(base + "--marker aruco:mine --dictionary " + std::string(FPR_ARUCO_MIP_36H12_YAML) + " " + image);
  ASSERT_EQ(file.exit_code, 0) << file.err;
  EXPECT_EQ(nlohmann::json::parse(file.out)[0]["detections"][0]["id"], 17);
  const CommandResult bad = RunDetect(base + "--marker aruco:mine --dictionary /no/dict.yml " + image);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("/no/dict.yml"), std::string::npos);
}

}  // namespace
