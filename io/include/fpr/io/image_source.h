// Camera frames from anywhere behind one interface, each stamped: a sequence
// dataset, an image folder or list, a video file, a V4L2 camera. This module
// (not vision/) owns the files and devices, so the vision algorithms stay free
// of I/O (README.md, Layout) and of OpenCV's videoio.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fpr/common/time.h"
#include "fpr/io/sequence.h"

namespace fpr::io {

struct StampedImage {
  TimeNs t_ns = 0;    // exposure time (sequences), frame time (folders, video), driver stamp (V4L2)
  cv::Mat gray;       // CV_8UC1; empty when `error` is set
  std::string name;   // file name, or "frame N"
  std::string error;  // why this frame could not be read; the source goes on
};

// Larger than any camera the toolkit flies (the Pi camera v2 has 8 MP); an
// image file that declares more is refused before it is decoded: a 69-byte
// PNG can declare 65535 x 65535 pixels, 4 GB once decoded.
inline constexpr long long kMaxImagePixels = 40'000'000;

// The width and height an image file's header declares, read without
// decoding (PNG, JPEG, PGM/PPM, BMP); nullopt for another format or a header
// that cannot be read.
std::optional<cv::Size> ImageHeaderSize(const std::string& path);

// An image file as 8-bit grey, or empty with `error` set: missing, not an
// image, a header over `max_pixels` or other than `expected` (both checked
// before decoding), a JPEG cut short (libjpeg would only warn and fill the
// rest with grey).
cv::Mat ReadGrayImage(const std::string& path, std::string& error, std::optional<cv::Size> expected = std::nullopt,
                      long long max_pixels = kMaxImagePixels);

class ImageSource {
 public:
  virtual ~ImageSource() = default;
  // The next frame; false at the end of the source (never for a live camera
  // unless it fails). A frame that cannot be read comes back with `error` set.
  virtual bool Next(StampedImage& frame) = 0;
  virtual std::string Describe() const = 0;
};

// Frames of a dataset, stamped from images.csv.
std::unique_ptr<ImageSource> OpenSequenceSource(const SequenceDataset& dataset);
// The given files in order, stamped i / rate_hz.
std::unique_ptr<ImageSource> OpenFileListSource(std::vector<std::string> files, double rate_hz);
// Every image file (.png, .jpg, .jpeg, .bmp, .pgm, .ppm, .tif, .tiff) of a
// folder, sorted by name, stamped i / rate_hz. Throws ConfigError for a missing
// folder or one without images.
std::unique_ptr<ImageSource> OpenFolderSource(const std::string& dir, double rate_hz);
// A video file, stamped by its own frame times. Throws ConfigError if OpenCV
// cannot open it.
std::unique_ptr<ImageSource> OpenVideoSource(const std::string& file);
// A V4L2 camera (e.g. /dev/video0) at the requested size and rate, stamped by
// the driver's buffer time. Throws ConfigError if the device cannot be opened.
std::unique_ptr<ImageSource> OpenV4l2Source(const std::string& device, int width, int height, double fps);

// A GStreamer pipeline ending in an appsink (the Pi camera: `libcamerasrc !
// video/x-raw,width=640,height=480,framerate=30/1 ! videoconvert !
// video/x-raw,format=GRAY8 ! appsink drop=true max-buffers=1`), through
// OpenCV's GStreamer backend. Its buffer times are the pipeline's running
// time, not a clock the program shares, so frames are stamped on arrival
// (the monotonic clock); the caller subtracts the camera's latency. Throws
// ConfigError when the pipeline does not start.
std::unique_ptr<ImageSource> OpenGStreamerSource(const std::string& pipeline);

}  // namespace fpr::io
