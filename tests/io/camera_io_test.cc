#include "fpr/io/camera_io.h"

#include <gtest/gtest.h>

#include "../support/marker_scenes.h"

#include <cmath>
#include <fstream>

#include "../support/command.h"
#include "fpr/common/config.h"

namespace fpr::io {
namespace {

using vision::CameraModel;

std::string Path(const std::string& rel) { return std::string(FPR_SOURCE_DIR) + "/" + rel; }

std::string Temp(const std::string& name, const std::string& text) {
  const std::string path = test::TempPath(name);
  std::ofstream(path) << text;
  return path;
}

void ExpectRejected(const std::string& text, std::initializer_list<std::string> parts) {
  try {
    CameraInfoFromYaml(text, "cam.yaml");
    ADD_FAILURE() << "expected ConfigError";
  } catch (const ConfigError& e) {
    for (const std::string& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

std::string Nominal(const std::string& from = "", const std::string& to = "") {
  std::string t = test::ReadTextFile(Path("data/cameras/rpi-v2-640x480.yaml"));
  if (!from.empty()) {
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
  }
  return t;
}

TEST(CameraInfoYaml, ReadsTheShippedCamera) {
  const CameraModel cam = LoadCamera(Path("data/cameras/rpi-v2-640x480.yaml"));
  EXPECT_EQ(cam.width, 640);
  EXPECT_EQ(cam.height, 480);
  EXPECT_DOUBLE_EQ(cam.fx, 530.0);
  EXPECT_DOUBLE_EQ(cam.cy, 239.5);
  EXPECT_DOUBLE_EQ(cam.distortion[1], -0.35);
  EXPECT_EQ(cam.name, "rpi-v2-640x480-nominal");
}

TEST(CameraInfoYaml, WriteThenReadIsExact) {
  CameraModel cam;
  cam.name = "test_cam";
  cam.width = 1280;
  cam.height = 960;
  cam.fx = 1001.123456789012;
  cam.fy = 999.987654321;
  cam.cx = 640.25;
  cam.cy = 470.75;
  cam.distortion = {0.1234567890123, -0.2, 1e-4, -2e-4, 0.03};
  const std::string path = Temp("cam_roundtrip.yaml", "");
  SaveCameraInfoYaml(cam, path);
  const CameraModel back = LoadCameraInfoYaml(path);
  EXPECT_EQ(back.name, cam.name);
  EXPECT_EQ(back.width, cam.width);
  test::ExpectSameIntrinsics(back, cam);
}

TEST(CameraInfoYaml, BadFilesNameTheProblem) {
  ExpectRejected(Nominal("image_width: 640\n", ""), {"cam.yaml", "missing required key 'image_width'"});
  ExpectRejected(Nominal("plumb_bob", "equidistant"), {"'distortion_model'", "plumb_bob"});
  ExpectRejected(Nominal("[530.0, 0.0, 319.5", "[530.0, 2.0, 319.5"), {"'camera_matrix'", "skew"});
  ExpectRejected(Nominal("[530.0, 0.0, 319.5", "[-530.0, 0.0, 319.5"), {"cam.yaml", "focal"});
  ExpectRejected(Nominal("319.5, 0.0, 530.0", "919.5, 0.0, 530.0"), {"principal point"});
  ExpectRejected(Nominal("data: [0.17, -0.35, 0.0, 0.0, 0.0]", "data: [0.17, -0.35]"),
                 {"'distortion_coefficients'", "got 2"});
  ExpectRejected(Nominal("  data: [530.0, 0.0, 319.5, 0.0, 530.0, 239.5, 0.0, 0.0, 1.0]", "  data: [530.0]"),
                 {"'camera_matrix.data'", "expected 9"});
  ExpectRejected(Nominal("image_height: 480", "image_height: -480"), {"'image_height'"});
  ExpectRejected("", {"cam.yaml", "empty"});
  EXPECT_THROW(LoadCameraInfoYaml("/no/such/cam.yaml"), ConfigError);
  EXPECT_THROW(LoadCamera(Temp("cam.txt", "x")), ConfigError);
}

// The ViSP XML layout of vpXmlParserCamera, written by hand (independent of the parser).
const char* kVispXml = R"(<?xml version="1.0"?>
<root>
  <camera>
    <name>Left</name>
    <image_width>640</image_width>
    <image_height>480</image_height>
    <model>
      <type>perspectiveProjWithoutDistortion</type>
      <px>600.5</px>
      <py>601.5</py>
      <u0>320.25</u0>
      <v0>240.75</v0>
    </model>
    <model>
      <type>perspectiveProjWithDistortion</type>
      <px>598.5</px>
      <py>599.5</py>
      <u0>319.25</u0>
      <v0>241.75</v0>
      <kud>-0.125</kud>
      <kdu>0.13</kdu>
    </model>
  </camera>
  <camera>
    <name>Right</name>
    <image_width>320</image_width>
    <image_height>240</image_height>
    <model>
      <type>perspectiveProjWithoutDistortion</type>
      <px>300</px>
      <py>300</py>
      <u0>160</u0>
      <v0>120</v0>
    </model>
  </camera>
</root>
)";

TEST(VispXml, ReadsTheDistortionModelAsPlumbBobK1) {
  const std::string path = Temp("cams.xml", kVispXml);
  const CameraModel left = LoadVispXml(path, "Left");
  EXPECT_EQ(left.width, 640);
  EXPECT_DOUBLE_EQ(left.fx, 598.5);
  EXPECT_DOUBLE_EQ(left.fy, 599.5);
  EXPECT_DOUBLE_EQ(left.cx, 319.25);
  EXPECT_DOUBLE_EQ(left.cy, 241.75);
  EXPECT_DOUBLE_EQ(left.distortion[0], -0.125);
  EXPECT_DOUBLE_EQ(left.distortion[1], 0.0);

  const CameraModel right = LoadVispXml(path, "Right");  // only the model without distortion
  EXPECT_EQ(right.width, 320);
  EXPECT_DOUBLE_EQ(right.fx, 300.0);
  EXPECT_FALSE(right.HasDistortion());
  EXPECT_EQ(LoadCamera(path).name, "Left");  // .xml dispatch, first camera
}

// Written through ViSP's own saver, read back through its parser.
TEST(VispXml, WriteThenReadKeepsThePinholeAndFitsTheRadialTerm) {
  CameraModel cam = LoadCamera(Path("data/cameras/rpi-v2-640x480.yaml"));
  // One radial term only: ViSP's kud is then plumb_bob's k1 exactly.
  cam.distortion = {0.17, 0, 0, 0, 0};
  const std::string path = test::TempPath("cam_visp.xml");
  const VispXmlFit exact = SaveVispXml(cam, path);
  EXPECT_NEAR(exact.kud, 0.17, 1e-9);
  EXPECT_LT(exact.max_error_kud_px, 1e-6);
  EXPECT_GT(exact.max_error_kdu_px, 0);  // the inverse of one term is not one term
  const CameraModel back = LoadVispXml(path);
  EXPECT_EQ(back.name, cam.name);
  EXPECT_EQ(back.width, 640);
  EXPECT_NEAR(back.fx, cam.fx, 1e-6);
  EXPECT_NEAR(back.cy, cam.cy, 1e-6);
  EXPECT_NEAR(back.distortion[0], 0.17, 1e-6);
  // The shipped lens (k1 and k2): the fit is approximate and says how much.
  cam = LoadCamera(Path("data/cameras/rpi-v2-640x480.yaml"));
  const VispXmlFit approx = SaveVispXml(cam, path);
  EXPECT_GT(approx.max_error_kud_px, 0.01);
  // Checked independently at the image corner: ViSP's model against plumb_bob.
  const Eigen::Vector2d corner = cam.UndistortToNormalized(Eigen::Vector2d(-0.5, -0.5));
  const Eigen::Vector2d visp = corner * (1 + approx.kud * corner.squaredNorm());
  const Eigen::Vector2d plumb = cam.Distort(corner);
  EXPECT_LE(std::hypot(cam.fx * (visp - plumb).x(), cam.fy * (visp - plumb).y()), approx.max_error_kud_px + 1e-9);
  EXPECT_NEAR(LoadVispXml(path).distortion[0], approx.kud, 1e-6);
}

TEST(VispXml, MissingCameraOrFileIsAnError) {
  const std::string path = Temp("cams2.xml", kVispXml);
  EXPECT_THROW(LoadVispXml(path, "Middle"), ConfigError);
  EXPECT_THROW(LoadVispXml("/no/such/file.xml"), ConfigError);
  EXPECT_THROW(LoadVispXml(Temp("garbage.xml", "<root><camera>")), ConfigError);
  // A value ViSP refuses by throwing (px = 0): a ConfigError naming the
  // file, not a vpException (the fuzz target's find).
  std::string zero = kVispXml;
  const std::size_t at = zero.find("<px>");
  ASSERT_NE(at, std::string::npos);
  zero.replace(at, zero.find("</px>") - at, "<px>0");
  const std::string bad = Temp("px0.xml", zero);
  try {
    (void)LoadVispXml(bad);
    ADD_FAILURE() << "px = 0 was read";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fpr::io
