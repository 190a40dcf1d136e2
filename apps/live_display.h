// The calibration wizard's live window: ViSP's X11 display (vpDisplayX)
// showing the camera image, the board's detected points, the points of the
// views taken so far, the image coverage and a status line, and reading the
// keyboard. ViSP 3.5's headers are not C++20 (vision/src/visp_camera_xml.h):
// this header is plain C++17 and only live_display.cc includes ViSP.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace fpr::apps {

class LiveDisplay {
 public:
  struct Overlay {
    std::vector<std::array<double, 2>> current;  // detected now, px (u, v)
    std::vector<std::array<double, 2>> taken;    // every point of the views taken
    std::vector<int> coverage;                   // points per cell, row-major, rows x cols
    int cols = 0, rows = 0;
    std::vector<std::string> lines;  // status text, top left
  };

  // Throws std::runtime_error when no X display can be opened (DISPLAY unset
  // or the server unreachable), naming it.
  LiveDisplay(int width, int height, const std::string& title);
  ~LiveDisplay();
  LiveDisplay(const LiveDisplay&) = delete;
  LiveDisplay& operator=(const LiveDisplay&) = delete;

  // `gray`: width x height 8-bit pixels, rows `stride` bytes apart.
  void Show(const unsigned char* gray, int stride, const Overlay& overlay);
  // The key pressed since the last call, 0 if none (never blocks).
  char PollKey();
  // What the window shows, as a PNG (through OpenCV).
  void SaveScreenshot(const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fpr::apps
