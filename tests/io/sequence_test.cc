// Sequence datasets: what is written is opened back, mocap interpolates, bad
// datasets name the file and the problem.
#include "fpr/io/sequence.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "../support/command.h"
#include "../support/marker_scenes.h"
#include "fpr/common/config.h"

namespace fpr::io {
namespace {

namespace fs = std::filesystem;

SequenceMeta Meta() {
  SequenceMeta m;
  m.marker = {"aruco:ARUCO_MIP_36h12", 3, 0.109, ""};
  m.camera_rate_hz = 20;
  m.description = "test";
  return m;
}

TEST(Sequence, WriteThenOpenGivesBackEverything) {
  const std::string dir = test::FreshPath("seq_roundtrip");
  const vision::CameraModel cam = test::ShippedCamera();
  std::mt19937 rng(4);
  Extrinsics e;
  e.X_BC = test::RandomMarkerPose(rng, 0.1, 30);
  std::vector<Pose> truth;
  {
    SequenceWriter w(dir, Meta(), cam, e);
    for (int i = 0; i < 3; ++i) {
      w.AddFrame(100 + 50 * i, cv::Mat(cam.height, cam.width, CV_8UC1, cv::Scalar(10 * i)));
      truth.push_back(test::RandomMarkerPose(rng, 1.0, 30));
      w.AddGroundTruth(100 + 50 * i, truth.back());
    }
    EXPECT_THROW(w.AddFrame(100, cv::Mat(cam.height, cam.width, CV_8UC1)), std::invalid_argument);
    EXPECT_THROW(w.AddFrame(1000, cv::Mat(10, 10, CV_8UC1)), std::invalid_argument);
  }
  EXPECT_THROW(SequenceWriter(dir, Meta(), cam, e), ConfigError);  // never overwrites
  const SequenceDataset d = SequenceDataset::Open(dir);
  EXPECT_EQ(d.meta().marker.family, "aruco:ARUCO_MIP_36h12");
  EXPECT_EQ(d.meta().marker.id, 3);
  EXPECT_EQ(d.meta().marker.size, 0.109);
  EXPECT_EQ(d.camera().fx, cam.fx);
  ASSERT_EQ(d.frames().size(), 3u);
  EXPECT_EQ(d.frames()[2].t_ns, 200);
  EXPECT_EQ(cv::imread(d.ImagePath(d.frames()[2]), cv::IMREAD_GRAYSCALE).at<std::uint8_t>(5, 5), 20);
  ASSERT_TRUE(d.extrinsics());
  ASSERT_EQ(d.groundtruth().size(), 3u);
  EXPECT_LT((d.GroundTruthAt(150)->matrix() - truth[1].matrix()).norm(), 1e-14);
  EXPECT_FALSE(d.GroundTruthAt(99));
  EXPECT_FALSE(d.GroundTruthAt(201));
  // Between samples: the interpolation passes through the middle.
  const Pose mid = *d.GroundTruthAt(125);
  EXPECT_LT((mid.translation() - 0.5 * (truth[0].translation() + truth[1].translation())).norm(), 1e-12);
  // X_CM = X_CB X_BP X_PM.
  const Pose X_CM = *d.CameraToMarkerAt(100);
  EXPECT_LT((Compose(Compose(e.X_PM, Inverse(X_CM)), Inverse(e.X_BC)).matrix() - truth[0].matrix()).norm(), 1e-12);
}

TEST(Sequence, MocapRoundTripsAndInterpolates) {
  const std::string dir = test::FreshPath("seq_mocap");
  const vision::CameraModel cam = test::ShippedCamera();
  std::mt19937 rng(5);
  std::vector<Pose> body, platform;
  {
    SequenceWriter w(dir, Meta(), cam, std::nullopt);
    w.AddFrame(100, cv::Mat(cam.height, cam.width, CV_8UC1, cv::Scalar(0)));
    for (int i = 0; i < 3; ++i) {
      body.push_back(test::RandomMarkerPose(rng, 1.0, 30));
      platform.push_back(test::RandomMarkerPose(rng, 1.0, 30));
      w.AddMocap(100 + 10 * i, body.back(), platform.back());
    }
    EXPECT_THROW(w.AddMocap(120, body[0], platform[0]), std::invalid_argument);
  }
  const SequenceDataset d = SequenceDataset::Open(dir);
  ASSERT_EQ(d.mocap().size(), 3u);
  EXPECT_LT((d.mocap()[2].X_WB.matrix() - body[2].matrix()).norm(), 1e-14);
  EXPECT_LT((d.MocapAt(110)->X_WP.matrix() - platform[1].matrix()).norm(), 1e-14);
  const MocapSample mid = *d.MocapAt(105);
  EXPECT_EQ(mid.t_ns, 105);
  EXPECT_LT((mid.X_WP.translation() - 0.5 * (platform[0].translation() + platform[1].translation())).norm(), 1e-12);
  const double half = RotationAngleBetween(Eigen::Quaterniond(body[0].linear()), Eigen::Quaterniond(body[1].linear()));
  EXPECT_NEAR(RotationAngleBetween(Eigen::Quaterniond(mid.X_WB.linear()), Eigen::Quaterniond(body[0].linear())),
              0.5 * half, 1e-9);
  EXPECT_FALSE(d.MocapAt(99));
  EXPECT_FALSE(d.MocapAt(121));
  // A missing column is named.
  std::ofstream(dir + "/mocap.csv") << "t_ns,b_px,b_py,b_pz,b_qw,b_qx,b_qy,b_qz,p_px\n1,0,0,0,1,0,0,0,0\n";
  try {
    SequenceDataset::Open(dir);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("mocap.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("p_py"), std::string::npos) << e.what();
  }
}

TEST(Sequence, BadDatasetsNameTheFileAndTheProblem) {
  const vision::CameraModel cam = test::ShippedCamera();
  test::ExpectConfigError([] { (void)SequenceDataset::Open("/no/such/sequence"); }, "no such directory");
  const std::string dir = test::FreshPath("seq_bad");
  { SequenceWriter w(dir, Meta(), cam, std::nullopt); }
  const std::string images = dir + "/images.csv";
  std::ofstream(images) << "t_ns,file\n5,images/missing.png\n";
  test::ExpectConfigError([&] { (void)SequenceDataset::Open(dir); }, "images/missing.png' does not exist");
  cv::imwrite(dir + "/images/a.png", cv::Mat(cam.height, cam.width, CV_8UC1));
  std::ofstream(images) << "t_ns,file\n5,images/a.png\n5,images/a.png\n";
  test::ExpectConfigError([&] { (void)SequenceDataset::Open(dir); }, "does not increase");
  std::ofstream(images) << "t_ns,file\n5,images/a.png\n";
  std::ofstream(dir + "/meta.yaml") << "format: fpr-sequence/9\nmarker: {family: tag36h11, id: 0, size: 0.1}\n";
  test::ExpectConfigError([&] { (void)SequenceDataset::Open(dir); }, "unsupported format 'fpr-sequence/9'");
  std::ofstream(dir + "/meta.yaml") << "format: fpr-sequence/1\nmarker: {family: tag99, id: 0, size: 0.1}\n";
  test::ExpectConfigError([&] { (void)SequenceDataset::Open(dir); }, "unknown marker family 'tag99'");
  std::ofstream(dir + "/meta.yaml") << "format: fpr-sequence/1\nmarker: {family: tag36h11, id: 0, size: 0}\n";
  test::ExpectConfigError([&] { (void)SequenceDataset::Open(dir); }, "marker.size");
  std::ofstream(dir + "/meta.yaml") << "format: fpr-sequence/1\nmarker: {family: tag36h11, id: 0, size: 0.1}\n";
  std::ofstream(dir + "/groundtruth.csv") << "t_ns,px,py,pz,qw,qx,qy\n5,0,0,0,1,0,0\n";
  test::ExpectConfigError([&] { (void)SequenceDataset::Open(dir); }, "no column 'qz'");
  fs::remove(dir + "/groundtruth.csv");
  EXPECT_EQ(SequenceDataset::Open(dir).frames().size(), 1u);
}

}  // namespace
}  // namespace fpr::io
