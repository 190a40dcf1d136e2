// Built as C++17: see visp_calibration.h.
#include "visp_calibration.h"

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpImagePoint.h>
#include <visp3/vision/vpCalibration.h>
#include <visp3/vision/vpPose.h>

#include <cstdio>
#include <exception>

namespace fpr::test {

bool VispCalibrate(const std::vector<VispView>& views, int width, int height, VispIntrinsics& out) {
  std::vector<vpCalibration> table;
  for (const VispView& v : views) {
    vpCalibration c;
    c.clearPoint();
    for (std::size_t k = 0; k < v.points.size(); ++k) {
      vpImagePoint ip(v.pixels[k][1], v.pixels[k][0]);  // ViSP: (i = row, j = column)
      c.addPoint(v.points[k][0], v.points[k][1], v.points[k][2], ip);
    }
    table.push_back(c);
  }
  vpCameraParameters cam;
  cam.initPersProjWithDistortion(width, width, 0.5 * width, 0.5 * height, 0, 0);
  double error = 0;
  try {
    // Each view's pose by ViSP's own pose estimation with a rough camera
    // (Lagrange needs non-planar points), then all views together with the
    // distortion by virtual visual servoing.
    for (std::size_t i = 0; i < table.size(); ++i) {
      vpPose pose;
      for (std::size_t k = 0; k < views[i].points.size(); ++k) {
        vpPoint P(views[i].points[k][0], views[i].points[k][1], views[i].points[k][2]);
        P.set_x((views[i].pixels[k][0] - cam.get_u0()) / cam.get_px());
        P.set_y((views[i].pixels[k][1] - cam.get_v0()) / cam.get_py());
        pose.addPoint(P);
      }
      vpHomogeneousMatrix cMo;
      pose.computePose(vpPose::DEMENTHON_VIRTUAL_VS, cMo);
      table[i].cMo = cMo;
      table[i].cMo_dist = cMo;
    }
    if (vpCalibration::computeCalibrationMulti(vpCalibration::CALIB_VIRTUAL_VS_DIST, table, cam, error, false) != 0) {
      return false;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vpCalibration: %s\n", e.what());
    return false;
  }
  out.px = cam.get_px();
  out.py = cam.get_py();
  out.u0 = cam.get_u0();
  out.v0 = cam.get_v0();
  out.kud = cam.get_kud();
  out.reprojection_error = error;
  return true;
}

}  // namespace fpr::test
