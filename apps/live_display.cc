// Built as C++17: see live_display.h.
#include "live_display.h"

#include <visp3/core/vpImage.h>
#include <visp3/core/vpImagePoint.h>
#include <visp3/gui/vpDisplayX.h>

#include <X11/Xlib.h>

#include <cerrno>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "fpr/common/files.h"

namespace fpr::apps {

struct LiveDisplay::Impl {
  vpImage<unsigned char> image;
  vpDisplayX display;
};

LiveDisplay::LiveDisplay(int width, int height, const std::string& title) {
  // vpDisplayX fails deep inside Xlib without a server: check first, with a
  // message a user can act on.
  const char* name = std::getenv("DISPLAY");
  if (name == nullptr || *name == '\0') {
    throw std::runtime_error("live mode needs an X display (DISPLAY is not set; run under X11 or xvfb-run)");
  }
  Display* probe = XOpenDisplay(name);
  if (probe == nullptr) throw std::runtime_error(std::string("cannot open X display '") + name + "'");
  impl_ = std::make_unique<Impl>();
  impl_->image.resize(static_cast<unsigned>(height), static_cast<unsigned>(width), 0);
  // The probe stays connected until ViSP's window is up: an X server with
  // no client left resets (Xvfb does at once), and a connection attempt
  // during the reset fails ("Can't connect display on server").
  try {
    impl_->display.init(impl_->image, 0, 0, title);
  } catch (...) {
    XCloseDisplay(probe);
    throw;
  }
  XCloseDisplay(probe);
}

LiveDisplay::~LiveDisplay() = default;

void LiveDisplay::Show(const unsigned char* gray, int stride, const Overlay& o) {
  vpImage<unsigned char>& I = impl_->image;
  for (unsigned r = 0; r < I.getHeight(); ++r) {
    const unsigned char* row = gray + static_cast<std::size_t>(r) * static_cast<std::size_t>(stride);
    for (unsigned c = 0; c < I.getWidth(); ++c) I[r][c] = row[c];
  }
  vpDisplay::display(I);
  // Coverage: each cell outlined, green once a view taken has a point in it.
  if (o.cols > 0 && o.rows > 0) {
    const double cw = static_cast<double>(I.getWidth()) / o.cols, ch = static_cast<double>(I.getHeight()) / o.rows;
    for (int r = 0; r < o.rows; ++r) {
      for (int c = 0; c < o.cols; ++c) {
        const bool covered = o.coverage[static_cast<std::size_t>(r * o.cols + c)] > 0;
        vpDisplay::displayRectangle(I, vpImagePoint(r * ch + 1, c * cw + 1), static_cast<unsigned>(cw - 2),
                                    static_cast<unsigned>(ch - 2), covered ? vpColor::darkGreen : vpColor::darkRed,
                                    false, 1);
      }
    }
  }
  for (const auto& p : o.taken) vpDisplay::displayPoint(I, vpImagePoint(p[1], p[0]), vpColor::cyan, 2);
  for (const auto& p : o.current) vpDisplay::displayCross(I, vpImagePoint(p[1], p[0]), 9, vpColor::green, 1);
  for (std::size_t k = 0; k < o.lines.size(); ++k) {
    vpDisplay::displayText(I, static_cast<int>(18 + 16 * k), 10, o.lines[k], vpColor::yellow);
  }
  vpDisplay::flush(I);
}

char LiveDisplay::PollKey() {
  char key[16] = {0};
  if (vpDisplay::getKeyboardEvent(impl_->image, key, false)) return key[0];
  return 0;
}

void LiveDisplay::SaveScreenshot(const std::string& path) {
  vpImage<vpRGBa> rgba;
  vpDisplay::getImage(impl_->image, rgba);
  cv::Mat bgr(static_cast<int>(rgba.getHeight()), static_cast<int>(rgba.getWidth()), CV_8UC3);
  for (unsigned r = 0; r < rgba.getHeight(); ++r) {
    for (unsigned c = 0; c < rgba.getWidth(); ++c) {
      const vpRGBa& p = rgba[r][c];
      bgr.at<cv::Vec3b>(static_cast<int>(r), static_cast<int>(c)) = cv::Vec3b(p.B, p.G, p.R);
    }
  }
  errno = 0;
  if (!cv::imwrite(path, bgr)) {
    // libpng says only "write error"; the disk's state says why.
    throw std::runtime_error(path + ": cannot write the screenshot (" + fpr::WriteFailureReason(path) + ")");
  }
}

}  // namespace fpr::apps
