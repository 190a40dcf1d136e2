// Built as C++17: see visp_hand_eye.h.
#include "visp_hand_eye.h"

#include <unistd.h>
#include <visp3/vision/vpHandEyeCalibration.h>

#include <cstdio>

namespace fpr::test {

namespace {

vpHomogeneousMatrix ToVisp(const Matrix4& m) {
  vpHomogeneousMatrix h;
  for (unsigned r = 0; r < 4; ++r) {
    for (unsigned c = 0; c < 4; ++c) h[r][c] = m[r * 4 + c];
  }
  return h;
}

// vpHandEyeCalibration::calibrate prints to stdout (ViSP 3.5): the file
// descriptor is pointed at /dev/null for the call.
class SilenceStdoutFd {
 public:
  SilenceStdoutFd() {
    std::fflush(stdout);
    saved_ = dup(1);
    std::FILE* null = std::fopen("/dev/null", "w");
    if (null) {
      dup2(fileno(null), 1);
      std::fclose(null);
    }
  }
  ~SilenceStdoutFd() {
    std::fflush(stdout);
    if (saved_ >= 0) {
      dup2(saved_, 1);
      close(saved_);
    }
  }

 private:
  int saved_ = -1;
};

}  // namespace

bool VispEyeInHand(const std::vector<Matrix4>& cMo, const std::vector<Matrix4>& rMe, Matrix4& eMc) {
  std::vector<vpHomogeneousMatrix> c, r;
  for (const Matrix4& m : cMo) c.push_back(ToVisp(m));
  for (const Matrix4& m : rMe) r.push_back(ToVisp(m));
  vpHomogeneousMatrix out;
  int status;
  {
    SilenceStdoutFd silence;
    status = vpHandEyeCalibration::calibrate(c, r, out);
  }
  for (unsigned i = 0; i < 4; ++i) {
    for (unsigned j = 0; j < 4; ++j) eMc[i * 4 + j] = out[i][j];
  }
  return status == 0;
}

}  // namespace fpr::test
