#include "fpr/io/image_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "fpr/common/config.h"

namespace fpr::io {

namespace fs = std::filesystem;

namespace {

TimeNs FrameTime(std::size_t index, double rate_hz) { return NsFromSeconds(static_cast<double>(index) / rate_hz); }

void ReadFile(const std::string& path, StampedImage& frame) {
  frame.name = path;
  frame.error.clear();
  frame.gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (frame.gray.empty()) frame.error = "cannot read the image (missing, empty or not an image)";
}

class FileListSource final : public ImageSource {
 public:
  FileListSource(std::vector<std::string> files, std::vector<TimeNs> stamps, std::string what)
      : files_(std::move(files)), stamps_(std::move(stamps)), what_(std::move(what)) {}
  bool Next(StampedImage& frame) override {
    if (next_ >= files_.size()) return false;
    frame.t_ns = stamps_[next_];
    ReadFile(files_[next_], frame);
    ++next_;
    return true;
  }
  std::string Describe() const override { return what_ + " (" + std::to_string(files_.size()) + " images)"; }

 private:
  std::vector<std::string> files_;
  std::vector<TimeNs> stamps_;
  std::string what_;
  std::size_t next_ = 0;
};

class CaptureSource final : public ImageSource {
 public:
  CaptureSource(std::unique_ptr<cv::VideoCapture> capture, std::string what, bool live)
      : capture_(std::move(capture)), what_(std::move(what)), live_(live) {}
  bool Next(StampedImage& frame) override {
    cv::Mat image;
    if (!capture_->read(image) || image.empty()) return false;
    // Video: the frame's presentation time; V4L2: the driver's buffer time.
    const double ms = capture_->get(cv::CAP_PROP_POS_MSEC);
    frame.t_ns = std::isfinite(ms) && (ms > 0 || index_ == 0) ? NsFromSeconds(ms * 1e-3) : last_ + 1;
    if (index_ > 0 && frame.t_ns <= last_) frame.t_ns = last_ + 1;  // keep stamps increasing
    last_ = frame.t_ns;
    frame.name = "frame " + std::to_string(index_++);
    frame.error.clear();
    if (image.channels() == 1) {
      frame.gray = image;
    } else {
      cv::cvtColor(image, frame.gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    }
    return true;
  }
  std::string Describe() const override { return what_ + (live_ ? " (live)" : ""); }

 private:
  std::unique_ptr<cv::VideoCapture> capture_;
  std::string what_;
  bool live_;
  int index_ = 0;
  TimeNs last_ = 0;
};

bool IsImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff"}) {
    if (ext == e) return true;
  }
  return false;
}

void CheckRate(double rate_hz) {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) {
    throw ConfigError("frame rate must be > 0 Hz, got " + std::to_string(rate_hz));
  }
}

}  // namespace

std::unique_ptr<ImageSource> OpenSequenceSource(const SequenceDataset& dataset) {
  std::vector<std::string> files;
  std::vector<TimeNs> stamps;
  for (const SequenceFrame& f : dataset.frames()) {
    files.push_back(dataset.ImagePath(f));
    stamps.push_back(f.t_ns);
  }
  return std::make_unique<FileListSource>(std::move(files), std::move(stamps), "sequence " + dataset.dir());
}

std::unique_ptr<ImageSource> OpenFileListSource(std::vector<std::string> files, double rate_hz) {
  CheckRate(rate_hz);
  std::vector<TimeNs> stamps;
  for (std::size_t i = 0; i < files.size(); ++i) stamps.push_back(FrameTime(i, rate_hz));
  return std::make_unique<FileListSource>(std::move(files), std::move(stamps), "image list");
}

std::unique_ptr<ImageSource> OpenFolderSource(const std::string& dir, double rate_hz) {
  CheckRate(rate_hz);
  if (!fs::is_directory(dir)) throw ConfigError(dir + ": no such image folder");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && IsImageFile(entry.path())) files.push_back(entry.path().string());
  }
  if (files.empty()) throw ConfigError(dir + ": no image files (.png, .jpg, .bmp, .pgm, .ppm, .tif)");
  std::sort(files.begin(), files.end());
  std::vector<TimeNs> stamps;
  for (std::size_t i = 0; i < files.size(); ++i) stamps.push_back(FrameTime(i, rate_hz));
  return std::make_unique<FileListSource>(std::move(files), std::move(stamps), "folder " + dir);
}

std::unique_ptr<ImageSource> OpenVideoSource(const std::string& file) {
  if (!fs::is_regular_file(file)) throw ConfigError(file + ": no such video file");
  // FFmpeg only: letting OpenCV try every backend on a file probes cameras
  // and GStreamer (warnings, and a libusb leak under LeakSanitizer) for
  // nothing a file needs.
  auto capture = std::make_unique<cv::VideoCapture>(file, cv::CAP_FFMPEG);
  if (!capture->isOpened()) throw ConfigError(file + ": OpenCV cannot open this video (format or codec)");
  return std::make_unique<CaptureSource>(std::move(capture), "video " + file, false);
}

std::unique_ptr<ImageSource> OpenV4l2Source(const std::string& device, int width, int height, double fps) {
  CheckRate(fps);
  if (!fs::exists(device)) throw ConfigError(device + ": no such camera device");
  auto capture = std::make_unique<cv::VideoCapture>(device, cv::CAP_V4L2);
  if (!capture->isOpened()) throw ConfigError(device + ": cannot open as a V4L2 camera");
  capture->set(cv::CAP_PROP_FRAME_WIDTH, width);
  capture->set(cv::CAP_PROP_FRAME_HEIGHT, height);
  capture->set(cv::CAP_PROP_FPS, fps);
  const int w = static_cast<int>(capture->get(cv::CAP_PROP_FRAME_WIDTH));
  const int h = static_cast<int>(capture->get(cv::CAP_PROP_FRAME_HEIGHT));
  if (w != width || h != height) {
    throw ConfigError(device + ": the camera gives " + std::to_string(w) + "x" + std::to_string(h) + ", not " +
                      std::to_string(width) + "x" + std::to_string(height));
  }
  return std::make_unique<CaptureSource>(std::move(capture), "camera " + device, true);
}

}  // namespace fpr::io
