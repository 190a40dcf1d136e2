// Image sources: folders, file lists and video stamped, bad frames reported
// without stopping the source.
#include "fpr/io/image_source.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "../support/command.h"
#include "../support/marker_scenes.h"
#include "fpr/common/config.h"

namespace fpr::io {
namespace {

namespace fs = std::filesystem;

TEST(ImageSources, FolderFilesAndVideoAreStampedAndBadFramesDoNotStopThem) {
  const std::string dir = test::FreshPath("folder_source");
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
  test::ExpectConfigError([] { (void)OpenFolderSource("/no/such/folder", 10.0); }, "no such image folder");
  test::ExpectConfigError([&] { (void)OpenFolderSource(dir, 0.0); }, "frame rate");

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
  test::ExpectConfigError([] { (void)OpenVideoSource("/no/such.avi"); }, "no such video file");
  test::ExpectConfigError([&] { (void)OpenVideoSource(dir + "/notes.txt"); }, "cannot open this video");
  // No camera on a CI machine: the error path only.
  test::ExpectConfigError([] { (void)OpenV4l2Source("/dev/video99", 640, 480, 20); }, "/dev/video99: no such camera device");
}

}  // namespace
}  // namespace fpr::io
