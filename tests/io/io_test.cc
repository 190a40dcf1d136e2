// CSV, extrinsics, sequence datasets and image sources.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "../support/command.h"
#include "../support/marker_scenes.h"
#include "fpr/common/config.h"
#include "fpr/io/csv.h"
#include "fpr/io/extrinsics.h"
#include "fpr/io/image_source.h"
#include "fpr/io/sequence.h"

namespace fpr::io {
namespace {

namespace fs = std::filesystem;

std::string Fresh(const std::string& name) {
  const std::string dir = test::TempPath(name);
  fs::remove_all(dir);
  return dir;
}

void ExpectError(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no error, expected one with '" << needle << "'";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Csv, ReadsByColumnNameAndNamesBadCells) {
  const std::string path = test::TempPath("t.csv");
  std::ofstream(path) << "file, t_ns\nimages/a.png,10\n\nimages/b.png , 20\r\n";
  const CsvTable t = CsvTable::Load(path);
  ASSERT_EQ(t.Rows(), 2u);
  EXPECT_EQ(t.Cell(1, t.Column("file")), "images/b.png");
  EXPECT_EQ(t.Int64(1, t.Column("t_ns")), 20);
  ExpectError([&] { (void)t.Column("x"); }, "no column 'x' (columns: file, t_ns)");
  std::ofstream(path) << "t_ns,v\n1,2.5\n2,abc\n";
  const CsvTable bad = CsvTable::Load(path);
  EXPECT_EQ(bad.Double(0, 1), 2.5);
  ExpectError([&] { (void)bad.Double(1, 1); }, path + ":3: column 'v': 'abc' is not a number");
  std::ofstream(path) << "a,b\n1\n";
  ExpectError([&] { (void)CsvTable::Load(path); }, path + ":2: 1 fields where the header has 2");
  ExpectError([&] { (void)CsvTable::Load("/no/such.csv"); }, "/no/such.csv: cannot open");
}

TEST(Csv, NumbersRoundTripExactly) {
  const std::string path = test::TempPath("n.csv");
  const double values[] = {0.1, -1e-300, 123456789.123456789, std::numbers::pi};
  {
    CsvWriter w(path, {"v"});
    for (double v : values) w.Row({CsvWriter::Num(v)});
    EXPECT_THROW(w.Row({"a,b"}), std::invalid_argument);
    EXPECT_THROW(w.Row({"1", "2"}), std::invalid_argument);
  }
  const CsvTable t = CsvTable::Load(path);
  ASSERT_EQ(t.Rows(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(t.Double(i, 0), values[i]);
}

TEST(Extrinsics, WriteThenReadIsExactAndBadFilesNameTheKey) {
  std::mt19937 rng(2);
  Extrinsics e;
  e.X_BC = test::RandomMarkerPose(rng, 0.1, 40);
  e.X_PM = test::RandomMarkerPose(rng, 0.05, 10);
  const std::string path = test::TempPath("extrinsics.yaml");
  SaveExtrinsics(e, path);
  const Extrinsics r = LoadExtrinsics(path);
  EXPECT_LT((r.X_BC.matrix() - e.X_BC.matrix()).norm(), 1e-15);
  EXPECT_LT((r.X_PM.matrix() - e.X_PM.matrix()).norm(), 1e-15);
  std::ofstream(path) << "X_BC: {p: [0, 0, 0], q: [1, 0, 0, 0]}\nX_PM: {p: [0, 0], q: [1, 0, 0, 0]}\n";
  ExpectError([&] { (void)LoadExtrinsics(path); }, "X_PM.p");
  std::ofstream(path) << "X_BC: {p: [0, 0, 0], q: [0, 0, 0, 0]}\nX_PM: {p: [0, 0, 0], q: [1, 0, 0, 0]}\n";
  ExpectError([&] { (void)LoadExtrinsics(path); }, "unit norm");
  std::ofstream(path) << "X_BC: {p: [0, 0, 0], q: [1, 0, 0, 0]}\n";
  ExpectError([&] { (void)LoadExtrinsics(path); }, "X_PM");
}

SequenceMeta Meta() {
  SequenceMeta m;
  m.marker = {"aruco:ARUCO_MIP_36h12", 3, 0.109, ""};
  m.camera_rate_hz = 20;
  m.description = "test";
  return m;
}

TEST(Sequence, WriteThenOpenGivesBackEverything) {
  const std::string dir = Fresh("seq_roundtrip");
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
  const std::string dir = Fresh("seq_mocap");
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
  ExpectError([] { (void)SequenceDataset::Open("/no/such/sequence"); }, "no such directory");
  const std::string dir = Fresh("seq_bad");
  { SequenceWriter w(dir, Meta(), cam, std::nullopt); }
  const std::string images = dir + "/images.csv";
  std::ofstream(images) << "t_ns,file\n5,images/missing.png\n";
  ExpectError([&] { (void)SequenceDataset::Open(dir); }, "images/missing.png' does not exist");
  cv::imwrite(dir + "/images/a.png", cv::Mat(cam.height, cam.width, CV_8UC1));
  std::ofstream(images) << "t_ns,file\n5,images/a.png\n5,images/a.png\n";
  ExpectError([&] { (void)SequenceDataset::Open(dir); }, "does not increase");
  std::ofstream(images) << "t_ns,file\n5,images/a.png\n";
  std::ofstream(dir + "/meta.yaml") << "format: fpr-sequence/9\nmarker: {family: tag36h11, id: 0, size: 0.1}\n";
  ExpectError([&] { (void)SequenceDataset::Open(dir); }, "unsupported format 'fpr-sequence/9'");
  std::ofstream(dir + "/meta.yaml") << "format: fpr-sequence/1\nmarker: {family: tag99, id: 0, size: 0.1}\n";
  ExpectError([&] { (void)SequenceDataset::Open(dir); }, "unknown marker family 'tag99'");
  std::ofstream(dir + "/meta.yaml") << "format: fpr-sequence/1\nmarker: {family: tag36h11, id: 0, size: 0}\n";
  ExpectError([&] { (void)SequenceDataset::Open(dir); }, "marker.size");
  std::ofstream(dir + "/meta.yaml") << "format: fpr-sequence/1\nmarker: {family: tag36h11, id: 0, size: 0.1}\n";
  std::ofstream(dir + "/groundtruth.csv") << "t_ns,px,py,pz,qw,qx,qy\n5,0,0,0,1,0,0\n";
  ExpectError([&] { (void)SequenceDataset::Open(dir); }, "no column 'qz'");
  fs::remove(dir + "/groundtruth.csv");
  EXPECT_EQ(SequenceDataset::Open(dir).frames().size(), 1u);
}

TEST(ImageSources, FolderFilesAndVideoAreStampedAndBadFramesDoNotStopThem) {
  const std::string dir = Fresh("folder_source");
  fs::create_directories(dir);
  for (int i = 0; i < 3; ++i) {
    cv::imwrite(dir + "/img_" + std::to_string(i) + ".png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(40 * (i + 1))));
  }
  std::ofstream(dir + "/notes.txt") << "not an image";
  std::ofstream(dir + "/img_1b.png") << "broken";
  auto folder = OpenFolderSource(dir, 10.0);
  StampedImage f;
  std::vector<TimeNs> stamps;
  std::vector<std::string> errors;
  while (folder->Next(f)) {
    stamps.push_back(f.t_ns);
    errors.push_back(f.error);
  }
  ASSERT_EQ(stamps.size(), 4u);  // .txt skipped, the broken PNG reported in place
  EXPECT_EQ(stamps[3], 300'000'000);
  EXPECT_TRUE(errors[0].empty());
  EXPECT_FALSE(errors[2].empty());  // img_1b.png sorts after img_1.png
  ExpectError([] { (void)OpenFolderSource("/no/such/folder", 10.0); }, "no such image folder");
  ExpectError([&] { (void)OpenFolderSource(dir, 0.0); }, "frame rate");

  // Video: written with OpenCV's MJPG writer, read back with its frame times.
  const std::string video = test::TempPath("clip.avi");
  {
    cv::VideoWriter w(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48), false);
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 5; ++i) w.write(cv::Mat(48, 64, CV_8UC1, cv::Scalar(50 * i)));
  }
  auto clip = OpenVideoSource(video);
  stamps.clear();
  double last_mean = -1;
  bool brighter = true;
  while (clip->Next(f)) {
    ASSERT_EQ(f.gray.type(), CV_8UC1);
    stamps.push_back(f.t_ns);
    const double m = cv::mean(f.gray)[0];
    brighter = brighter && m > last_mean;
    last_mean = m;
  }
  ASSERT_EQ(stamps.size(), 5u);
  EXPECT_TRUE(brighter);
  for (std::size_t i = 1; i < stamps.size(); ++i) EXPECT_NEAR(SecondsFromNs(stamps[i] - stamps[i - 1]), 0.04, 1e-3);
  ExpectError([] { (void)OpenVideoSource("/no/such.avi"); }, "no such video file");
  ExpectError([&] { (void)OpenVideoSource(dir + "/notes.txt"); }, "cannot open this video");
  // No camera on a CI machine: the error path only.
  ExpectError([] { (void)OpenV4l2Source("/dev/video99", 640, 480, 20); }, "/dev/video99: no such camera device");
}

}  // namespace
}  // namespace fpr::io
