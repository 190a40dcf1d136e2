#include "fpr/io/camera_io.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "fpr/common/config.h"
#include "fpr/io/output.h"
#include "visp_camera_xml.h"

namespace fpr::io {

using vision::CameraModel;

namespace {

// A ROS matrix entry {rows, cols, data}; checks the declared and actual sizes.
std::vector<double> RosMatrix(const ConfigNode& node, int rows, int cols) {
  node.ExpectOnlyKeys({"rows", "cols", "data"});
  const long long r = node.GetInt("rows");
  const long long c = node.GetInt("cols");
  if (r != rows || c != cols) {
    node.Fail("expected a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix, got " + std::to_string(r) +
              "x" + std::to_string(c));
  }
  return node.Child("data").AsDoubleList(Range::Any(), static_cast<std::size_t>(rows * cols));
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string Row(std::initializer_list<double> values) {
  std::string s = "[";
  for (double v : values) s += (s.size() > 1 ? ", " : "") + Num(v);
  return s + "]";
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

namespace {

CameraModel ParseCameraInfo(const ConfigNode& root) {
  const std::string& source_name = root.source();
  root.ExpectOnlyKeys({"image_width", "image_height", "camera_name", "camera_matrix", "distortion_model",
                       "distortion_coefficients", "rectification_matrix", "projection_matrix"});
  CameraModel cam;
  // A camera a marker can be seen with: 16 px a side at least (a 1x1
  // "camera" was accepted and rendered nothing), 100k at most.
  cam.width = static_cast<int>(root.GetInt("image_width", 16, 100000));
  cam.height = static_cast<int>(root.GetInt("image_height", 16, 100000));
  cam.name = root.Has("camera_name") ? root.GetString("camera_name") : "camera";

  const ConfigNode Kn = root.Child("camera_matrix");
  const std::vector<double> K = RosMatrix(Kn, 3, 3);
  if (K[1] != 0.0) Kn.Fail("non-zero skew K[0][1] = " + Num(K[1]) + " is not supported");
  if (K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0) {
    Kn.Fail("expected [fx, 0, cx, 0, fy, cy, 0, 0, 1]");
  }
  cam.fx = K[0];
  cam.cx = K[2];
  cam.fy = K[4];
  cam.cy = K[5];
  // A focal length of a lens: a tenth of a pixel (fx = 1e-9) is a wrong file.
  for (const auto& [v, what] : {std::pair{cam.fx, "fx"}, std::pair{cam.fy, "fy"}}) {
    if (!(v >= 1.0 && v <= 1e6))
      Kn.Fail(std::string(what) + " = " + Num(v) + " px is not a focal length in [1, 1e6] px");
  }
  if (!(cam.cx > -cam.width && cam.cx < 2.0 * cam.width && cam.cy > -cam.height && cam.cy < 2.0 * cam.height)) {
    Kn.Fail("the principal point (" + Num(cam.cx) + ", " + Num(cam.cy) + ") is far outside the " +
            std::to_string(cam.width) + "x" + std::to_string(cam.height) + " image");
  }

  const std::string model = root.Child("distortion_model").AsEnum({"plumb_bob"});
  (void)model;
  const ConfigNode Dn = root.Child("distortion_coefficients");
  Dn.ExpectOnlyKeys({"rows", "cols", "data"});
  const std::size_t nd = Dn.Child("data").Size();
  if (nd != 4 && nd != 5)
    Dn.Fail("plumb_bob takes 5 coefficients k1, k2, p1, p2, k3 (or 4 with k3 = 0), got " + std::to_string(nd));
  const std::vector<double> D = Dn.Child("data").AsDoubleList();
  for (std::size_t i = 0; i < nd; ++i) cam.distortion[i] = D[i];

  if (const auto Rn = root.OptionalChild("rectification_matrix")) {
    const std::vector<double> R = RosMatrix(*Rn, 3, 3);
    const std::vector<double> I = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (std::size_t i = 0; i < 9; ++i) {
      if (std::abs(R[i] - I[i]) > 1e-9) Rn->Fail("only monocular cameras (identity rectification) are supported");
    }
  }
  if (const auto Pn = root.OptionalChild("projection_matrix")) RosMatrix(*Pn, 3, 4);  // checked, not used
  cam.Validate(source_name);
  return cam;
}

}  // namespace

CameraModel CameraInfoFromYaml(const std::string& text, const std::string& source_name) {
  return ParseCameraInfo(ConfigNode::LoadString(text, source_name));
}

CameraModel LoadCameraInfoYaml(const std::string& path) { return ParseCameraInfo(ConfigNode::LoadFile(path)); }

std::string CameraInfoToYaml(const CameraModel& c) {
  const auto& d = c.distortion;
  std::ostringstream y;
  y << "image_width: " << c.width << "\n"
    << "image_height: " << c.height << "\n"
    << "camera_name: " << c.name << "\n"
    << "camera_matrix:\n  rows: 3\n  cols: 3\n  data: " << Row({c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1}) << "\n"
    << "distortion_model: plumb_bob\n"
    << "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: " << Row({d[0], d[1], d[2], d[3], d[4]}) << "\n"
    << "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: " << Row({1, 0, 0, 0, 1, 0, 0, 0, 1}) << "\n"
    << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: " << Row({c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0})
    << "\n";
  return y.str();
}

void SaveCameraInfoYaml(const CameraModel& camera, const std::string& path) {
  WriteFileAtomically(path, CameraInfoToYaml(camera));
}

CameraModel LoadVispXml(const std::string& path, const std::string& camera_name) {
  if (!std::ifstream(path)) throw ConfigError(path + ": cannot open camera file");
  internal::VispCameraXml xml;
  std::string error;
  if (!internal::ReadVispCameraXml(path, camera_name, xml, error)) throw ConfigError(path + ": " + error);
  CameraModel cam;
  cam.name = xml.name.empty() ? "camera" : xml.name;
  cam.width = static_cast<int>(xml.width);
  cam.height = static_cast<int>(xml.height);
  cam.fx = xml.px;
  cam.fy = xml.py;
  cam.cx = xml.u0;
  cam.cy = xml.v0;
  cam.distortion[0] = xml.kud;  // ViSP: u = u0 + px x (1 + kud r^2), plumb_bob's k1
  cam.Validate(path);
  return cam;
}

VispXmlFit SaveVispXml(const CameraModel& camera, const std::string& path) {
  camera.Validate(path);
  VispXmlFit fit;
  internal::VispCameraXml xml;
  xml.name = camera.name;
  xml.width = static_cast<unsigned>(camera.width);
  xml.height = static_cast<unsigned>(camera.height);
  xml.px = camera.fx;
  xml.py = camera.fy;
  xml.u0 = camera.cx;
  xml.v0 = camera.cy;
  xml.has_distortion = camera.HasDistortion();
  if (xml.has_distortion) {
    // Pixels on a grid over the image: their undistorted normalized
    // coordinates (exact inverse), and the distorted ones (K^-1 only).
    std::vector<Eigen::Vector2d> pixels, undistorted;
    constexpr int kSteps = 24;
    for (int j = 0; j <= kSteps; ++j) {
      for (int i = 0; i <= kSteps; ++i) {
        pixels.emplace_back(-0.5 + camera.width * i / double(kSteps), -0.5 + camera.height * j / double(kSteps));
      }
    }
    undistorted.resize(pixels.size());
    camera.UndistortToNormalized(pixels, undistorted);
    double num_ud = 0, den_ud = 0, num_du = 0, den_du = 0;
    std::vector<Eigen::Vector2d> distorted(pixels.size());
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      const Eigen::Vector2d& xu = undistorted[k];
      const Eigen::Vector2d xd((pixels[k].x() - camera.cx) / camera.fx, (pixels[k].y() - camera.cy) / camera.fy);
      distorted[k] = xd;
      const Eigen::Vector2d a = xu * xu.squaredNorm();  // kud's regressor: xd = xu + kud a
      num_ud += a.dot(xd - xu);
      den_ud += a.squaredNorm();
      const Eigen::Vector2d b = xd * xd.squaredNorm();  // kdu's: xu = xd + kdu b
      num_du += b.dot(xu - xd);
      den_du += b.squaredNorm();
    }
    fit.kud = den_ud > 0 ? num_ud / den_ud : 0;
    fit.kdu = den_du > 0 ? num_du / den_du : 0;
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      const Eigen::Vector2d& xu = undistorted[k];
      const Eigen::Vector2d& xd = distorted[k];
      const Eigen::Vector2d e_ud = xu * (1 + fit.kud * xu.squaredNorm()) - xd;
      const Eigen::Vector2d e_du = xd * (1 + fit.kdu * xd.squaredNorm()) - xu;
      fit.max_error_kud_px = std::max(fit.max_error_kud_px, std::hypot(camera.fx * e_ud.x(), camera.fy * e_ud.y()));
      fit.max_error_kdu_px = std::max(fit.max_error_kdu_px, std::hypot(camera.fx * e_du.x(), camera.fy * e_du.y()));
    }
    xml.kud = fit.kud;
    xml.kdu = fit.kdu;
  }
  std::string error;
  if (!internal::WriteVispCameraXml(path, xml, error)) throw ConfigError(path + ": " + error);
  return fit;
}

CameraModel LoadCamera(const std::string& path) {
  if (EndsWith(path, ".yaml") || EndsWith(path, ".yml")) return LoadCameraInfoYaml(path);
  if (EndsWith(path, ".xml")) return LoadVispXml(path);
  throw ConfigError(path + ": unknown camera file type (expected .yaml/.yml camera_info or .xml ViSP)");
}

}  // namespace fpr::io
