// Image sources: folders, file lists and video stamped, bad frames reported
// without stopping the source.
#include "fpr/io/image_source.h"

#include <gtest/gtest.h>

#include <chrono>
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

// A PNG of 69 bytes whose header declares `w` x `h` pixels.
std::string WriteHugePngHeader(const std::string& path, std::uint32_t w, std::uint32_t h) {
  std::string b = "\x89PNG\r\n\x1a\n";
  b += std::string("\0\0\0\x0d", 4) + "IHDR";
  for (std::uint32_t v : {w, h}) {
    for (int k = 3; k >= 0; --k) b += static_cast<char>((v >> (8 * k)) & 0xFF);
  }
  b += std::string("\x08\0\0\0\0", 5);
  b += std::string(69 - b.size(), '\0');
  std::ofstream(path, std::ios::binary) << b;
  return path;
}

// The header sizes against what OpenCV itself writes, in each format read.
TEST(ImageFiles, HeadersGiveTheSizeWithoutDecoding) {
  const std::string dir = test::FreshPath("image_headers");
  fs::create_directories(dir);
  const cv::Mat img(37, 53, CV_8UC1, cv::Scalar(90));
  for (const char* ext : {".png", ".jpg", ".pgm", ".bmp"}) {
    const std::string path = dir + "/a" + ext;
    ASSERT_TRUE(cv::imwrite(path, img)) << ext;
    const std::optional<cv::Size> s = ImageHeaderSize(path);
    ASSERT_TRUE(s) << ext;
    EXPECT_EQ(*s, cv::Size(53, 37)) << ext;
    std::string error;
    EXPECT_FALSE(ReadGrayImage(path, error).empty()) << ext << ": " << error;
    EXPECT_TRUE(ReadGrayImage(path, error, cv::Size(640, 480)).empty()) << ext;
    EXPECT_NE(error.find("53x37, the camera 640x480"), std::string::npos) << error;
  }
  EXPECT_FALSE(ImageHeaderSize(dir + "/missing.png"));
}

TEST(ImageFiles, AHugeDeclaredImageIsRefusedBeforeDecodingAndACutJpegIsRefused) {
  const std::string dir = test::FreshPath("image_hostile");
  fs::create_directories(dir);
  std::string error;
  const std::string huge = WriteHugePngHeader(dir + "/huge.png", 65535, 65535);
  EXPECT_TRUE(ReadGrayImage(huge, error).empty());
  EXPECT_NE(error.find("declares 65535x65535"), std::string::npos) << error;
  // A JPEG cut in half: libjpeg only warns and fills the rest.
  const cv::Mat img(120, 160, CV_8UC1, cv::Scalar(0));
  cv::randu(img, 0, 255);
  ASSERT_TRUE(cv::imwrite(dir + "/whole.jpg", img));
  std::ifstream in(dir + "/whole.jpg", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(dir + "/cut.jpg", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_FALSE(ReadGrayImage(dir + "/whole.jpg", error).empty()) << error;
  EXPECT_TRUE(ReadGrayImage(dir + "/cut.jpg", error).empty());
  EXPECT_NE(error.find("cut short"), std::string::npos) << error;
  EXPECT_TRUE(ReadGrayImage(dir, error).empty());
  EXPECT_NE(error.find("folder"), std::string::npos) << error;
  // The image fuzz target's find: 256 bytes of JPEG whose frame header
  // (21574 x 20041) sits behind stray bytes that libjpeg skips; the header
  // check now skips them too, and refuses it before decoding.
  const std::string stray = std::string(FPR_SOURCE_DIR) + "/tests/fuzz/image/crash-07caad034576";
  const std::optional<cv::Size> declared = ImageHeaderSize(stray);
  ASSERT_TRUE(declared.has_value());
  EXPECT_EQ(*declared, cv::Size(21574, 20041));
  EXPECT_TRUE(ReadGrayImage(stray, error).empty());
  EXPECT_NE(error.find("declares 21574x20041"), std::string::npos) << error;
  EXPECT_EQ(ImageHeaderSize(dir + "/whole.jpg"), std::optional<cv::Size>(cv::Size(160, 120)))
      << "a plain JPEG still reads";
}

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
  test::ExpectConfigError([] { (void)OpenV4l2Source("/dev/video99", 640, 480, 20); },
                          "/dev/video99: no such camera device");
}

}  // namespace
}  // namespace fpr::io

namespace fpr::io {
namespace {

// A GStreamer pipeline as the Pi camera's (libcamerasrc replaced by a test
// source): grey frames of the asked size, stamped on arrival on the
// monotonic clock, increasing. A pipeline that cannot start is named.
TEST(GStreamerSource, FramesFromAPipelineStampedOnArrival) {
  const auto now_ns = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  const TimeNs before = now_ns();
  auto source = OpenGStreamerSource(
      "videotestsrc num-buffers=10 pattern=ball ! video/x-raw,width=64,height=48,framerate=50/1 ! videoconvert ! "
      "video/x-raw,format=GRAY8 ! appsink");
  StampedImage frame;
  int frames = 0;
  TimeNs last = 0;
  while (source->Next(frame)) {
    ASSERT_TRUE(frame.error.empty()) << frame.error;
    EXPECT_EQ(frame.gray.type(), CV_8UC1);
    EXPECT_EQ(frame.gray.size(), cv::Size(64, 48));
    EXPECT_GT(frame.t_ns, last);
    EXPECT_GE(frame.t_ns, before);
    EXPECT_LE(frame.t_ns, now_ns());
    last = frame.t_ns;
    ++frames;
  }
  EXPECT_EQ(frames, 10);
  test::ExpectConfigError([] { OpenGStreamerSource("nosuchelement ! appsink"); }, "does not start");
}

}  // namespace
}  // namespace fpr::io
