#include "fpr/io/image_source.h"

#include <chrono>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "fpr/common/config.h"
#include "fpr/common/files.h"

namespace fpr::io {

namespace fs = std::filesystem;

namespace {

TimeNs FrameTime(std::size_t index, double rate_hz) { return NsFromSeconds(static_cast<double>(index) / rate_hz); }

void ReadFile(const std::string& path, StampedImage& frame) {
  frame.name = path;
  frame.error.clear();
  frame.gray = ReadGrayImage(path, frame.error);
}

std::uint32_t BigEndian(const unsigned char* p, int bytes) {
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

// A JPEG's SOFn segment: its frame size.
std::optional<cv::Size> JpegSize(std::ifstream& in) {
  in.seekg(2);
  unsigned char m[4];
  for (int segments = 0; segments < 1000; ++segments) {
    // libjpeg skips any bytes before a marker (with a warning) and fill
    // 0xFF bytes: so must this, or a frame header behind a few stray bytes
    // goes unseen and libjpeg decodes whatever size it declares (the image
    // fuzz target: 256 bytes decoded to 432 Mpixel).
    int c = 0;
    do {
      c = in.get();
    } while (c != std::char_traits<char>::eof() && c != 0xFF);
    while (c == 0xFF) c = in.get();
    if (c == std::char_traits<char>::eof()) return std::nullopt;
    const int marker = c;
    if (marker == 0xD9) return std::nullopt;                                               // EOI before a frame
    if (marker == 0x01 || marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // no length
    if (!in.read(reinterpret_cast<char*>(m + 2), 2)) return std::nullopt;
    const std::uint32_t length = BigEndian(m + 2, 2);
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      unsigned char f[5];
      if (!in.read(reinterpret_cast<char*>(f), 5)) return std::nullopt;
      return cv::Size(static_cast<int>(BigEndian(f + 3, 2)), static_cast<int>(BigEndian(f + 1, 2)));
    }
    if (length < 2) return std::nullopt;
    in.seekg(length - 2, std::ios::cur);
  }
  return std::nullopt;
}

// A JPEG ends with its EOI marker (FF D9), perhaps followed by padding.
bool JpegComplete(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const std::streamoff size = in.tellg();
  const std::streamoff tail = std::min<std::streamoff>(size, 64);
  std::string t(static_cast<std::size_t>(tail), '\0');
  in.seekg(size - tail);
  in.read(t.data(), tail);
  return t.find("\xFF\xD9") != std::string::npos;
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
  CaptureSource(std::unique_ptr<cv::VideoCapture> capture, std::string what, bool live, bool stamp_on_arrival = false)
      : capture_(std::move(capture)), what_(std::move(what)), live_(live), stamp_on_arrival_(stamp_on_arrival) {}
  bool Next(StampedImage& frame) override {
    cv::Mat image;
    if (!capture_->read(image) || image.empty()) return false;
    // Video: the frame's presentation time; V4L2: the driver's buffer time
    // (CLOCK_MONOTONIC); GStreamer: the arrival on the monotonic clock.
    const double ms =
        stamp_on_arrival_
            ? std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count()
            : capture_->get(cv::CAP_PROP_POS_MSEC);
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
  bool stamp_on_arrival_;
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

std::optional<cv::Size> ImageHeaderSize(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char h[26] = {};
  if (!in.read(reinterpret_cast<char*>(h), 2)) return std::nullopt;
  if (h[0] == 0xFF && h[1] == 0xD8) return JpegSize(in);
  in.read(reinterpret_cast<char*>(h + 2), 24);
  const std::streamsize got = 2 + in.gcount();
  if (got >= 24 && h[0] == 0x89 && h[1] == 'P' && h[2] == 'N' && h[3] == 'G') {
    return cv::Size(static_cast<int>(BigEndian(h + 16, 4)), static_cast<int>(BigEndian(h + 20, 4)));
  }
  if (got >= 26 && h[0] == 'B' && h[1] == 'M') {
    const auto le = [&](int o) {
      return static_cast<std::int32_t>(h[o] | (h[o + 1] << 8) | (h[o + 2] << 16) |
                                       (static_cast<std::uint32_t>(h[o + 3]) << 24));
    };
    return cv::Size(std::abs(le(18)), std::abs(le(22)));
  }
  if (h[0] == 'P' && h[1] >= '1' && h[1] <= '6') {
    // Netpbm: "P5 <w> <h> ...", comments allowed between the fields.
    in.clear();
    in.seekg(2);
    long long dims[2] = {0, 0};
    for (long long& d : dims) {
      in >> std::ws;
      while (in.peek() == '#') {
        std::string comment;
        std::getline(in, comment);
        in >> std::ws;
      }
      if (!(in >> d) || d < 0 || d > std::numeric_limits<int>::max()) return std::nullopt;
    }
    return cv::Size(static_cast<int>(dims[0]), static_cast<int>(dims[1]));
  }
  return std::nullopt;
}

cv::Mat ReadGrayImage(const std::string& path, std::string& error, std::optional<cv::Size> expected,
                      long long max_pixels) {
  error.clear();
  if (IsDirectory(path)) {
    error = "is a folder, not an image";
    return {};
  }
  if (const std::optional<cv::Size> s = ImageHeaderSize(path)) {
    const long long pixels = static_cast<long long>(s->width) * s->height;
    if (pixels > max_pixels) {
      error = "the image declares " + std::to_string(s->width) + "x" + std::to_string(s->height) +
              " pixels, more than " + std::to_string(max_pixels) + " (not decoded)";
      return {};
    }
    if (expected && *s != *expected) {
      error = "the image is " + std::to_string(s->width) + "x" + std::to_string(s->height) + ", the camera " +
              std::to_string(expected->width) + "x" + std::to_string(expected->height) + " (not decoded)";
      return {};
    }
  }
  cv::Mat gray;
  try {
    // The sensor's own pixel grid, whatever an EXIF orientation tag says:
    // the calibration and the header check above are for that grid.
    gray = cv::imread(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    error = std::string("cannot decode the image (") + e.what() + ")";
    return {};
  }
  if (gray.empty()) {
    error = "cannot read the image (missing, empty or not an image)";
    return {};
  }
  // A format whose header is not read above (TIFF, ...) is bounded only by
  // OpenCV's own limit (2^30 pixels) while decoding; the result is held to
  // ours all the same.
  if (static_cast<long long>(gray.rows) * gray.cols > max_pixels) {
    error = "the image is " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + " pixels, more than " +
            std::to_string(max_pixels);
    return {};
  }
  std::ifstream in(path, std::ios::binary);
  unsigned char m[2] = {};
  in.read(reinterpret_cast<char*>(m), 2);
  if (m[0] == 0xFF && m[1] == 0xD8 && !JpegComplete(path)) {
    error = "the JPEG is cut short (no end marker): part of the image is missing";
    return {};
  }
  return gray;
}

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
  if (!IsDirectory(dir)) throw ConfigError(dir + ": no such image folder");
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
  if (!IsRegularFile(file)) throw ConfigError(file + ": no such video file");
  // FFmpeg would open a still image as a one-frame video and decode
  // whatever size its header declares.
  if (ImageHeaderSize(file)) {
    throw ConfigError(file + ": an image, not a video (give images as files or --folder)");
  }
  // FFmpeg only: letting OpenCV try every backend on a file probes cameras
  // and GStreamer (warnings, and a libusb leak under LeakSanitizer) for
  // nothing a file needs.
  auto capture = std::make_unique<cv::VideoCapture>(file, cv::CAP_FFMPEG);
  if (!capture->isOpened()) throw ConfigError(file + ": OpenCV cannot open this video (format or codec)");
  const double w = capture->get(cv::CAP_PROP_FRAME_WIDTH), h = capture->get(cv::CAP_PROP_FRAME_HEIGHT);
  if (!(w * h <= static_cast<double>(kMaxImagePixels))) {
    throw ConfigError(file + ": frames of " + std::to_string(static_cast<long long>(w)) + "x" +
                      std::to_string(static_cast<long long>(h)) + " pixels, more than " +
                      std::to_string(kMaxImagePixels));
  }
  return std::make_unique<CaptureSource>(std::move(capture), "video " + file, false);
}

std::unique_ptr<ImageSource> OpenV4l2Source(const std::string& device, int width, int height, double fps) {
  CheckRate(fps);
  if (!PathExists(device)) throw ConfigError(device + ": no such camera device");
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

std::unique_ptr<ImageSource> OpenGStreamerSource(const std::string& pipeline) {
  auto capture = std::make_unique<cv::VideoCapture>(pipeline, cv::CAP_GSTREAMER);
  if (!capture->isOpened()) {
    throw ConfigError("the GStreamer pipeline '" + pipeline +
                      "' does not start (check it with gst-launch-1.0; it must end in an appsink)");
  }
  return std::make_unique<CaptureSource>(std::move(capture), "gstreamer " + pipeline, true, true);
}

}  // namespace fpr::io
