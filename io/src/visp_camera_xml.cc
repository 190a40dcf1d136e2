// Built as C++17: see visp_camera_xml.h.
#include "visp_camera_xml.h"

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpXmlParserCamera.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

namespace fpr::io::internal {

namespace {

// ViSP's parser matches cameras by name only; an empty name matches none. For
// "the first camera" we read the first <name> inside the first <camera>
// element, which is all of the layout ViSP itself accepts.
std::string FirstCameraName(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const std::size_t camera = text.find("<camera>");
  if (camera == std::string::npos) return "";
  const std::size_t open = text.find("<name>", camera);
  const std::size_t close = text.find("</name>", open);
  if (open == std::string::npos || close == std::string::npos) return "";
  std::string name = text.substr(open + 6, close - open - 6);
  const std::size_t first = name.find_first_not_of(" \t\r\n");
  const std::size_t last = name.find_last_not_of(" \t\r\n");
  return first == std::string::npos ? "" : name.substr(first, last - first + 1);
}

// vpXmlParserCamera prints what it finds to std::cout; a library must not.
class SilenceStdout {
 public:
  SilenceStdout() : saved_(std::cout.rdbuf(sink_.rdbuf())) {}
  ~SilenceStdout() { std::cout.rdbuf(saved_); }

 private:
  std::ostringstream sink_;
  std::streambuf* saved_;
};

}  // namespace

bool ReadVispCameraXml(const std::string& path, const std::string& requested_name, VispCameraXml& out,
                       std::string& error) {
  const std::string camera_name = requested_name.empty() ? FirstCameraName(path) : requested_name;
  if (camera_name.empty()) {
    error = "no <camera> with a <name> in the file";
    return false;
  }
  SilenceStdout silence;
  vpXmlParserCamera parser;
  vpCameraParameters cam;
  // Try the model with distortion first; ViSP reports an error when the file
  // has no such <model> for that camera, then fall back to the one without.
  out.has_distortion = true;
  // ViSP throws, besides returning a code, for values it refuses (px = 0;
  // found by the fuzz target): either way the file is the user's to fix.
  try {
    if (parser.parse(cam, path, camera_name, vpCameraParameters::perspectiveProjWithDistortion) !=
        vpXmlParserCamera::SEQUENCE_OK) {
      out.has_distortion = false;
      if (parser.parse(cam, path, camera_name, vpCameraParameters::perspectiveProjWithoutDistortion) !=
          vpXmlParserCamera::SEQUENCE_OK) {
        error = "no perspective camera model" +
                (camera_name.empty() ? std::string() : " for camera '" + camera_name + "'") +
                " that ViSP can parse (Kannala-Brandt is not supported)";
        return false;
      }
    }
  } catch (const std::exception& e) {  // vpException is a std::exception
    error = std::string("ViSP refuses the camera: ") + e.what();
    return false;
  }
  out.name = parser.getCameraName();
  out.width = parser.getWidth();
  out.height = parser.getHeight();
  out.px = cam.get_px();
  out.py = cam.get_py();
  out.u0 = cam.get_u0();
  out.v0 = cam.get_v0();
  out.kud = out.has_distortion ? cam.get_kud() : 0.0;
  return true;
}

bool WriteVispCameraXml(const std::string& path, const VispCameraXml& c, std::string& error) {
  SilenceStdout silence;
  std::remove(path.c_str());  // save() appends to an existing file
  vpXmlParserCamera parser;
  vpCameraParameters plain;
  plain.initPersProjWithoutDistortion(c.px, c.py, c.u0, c.v0);
  if (parser.save(plain, path, c.name, c.width, c.height) != vpXmlParserCamera::SEQUENCE_OK) {
    error = "ViSP could not write the file";
    return false;
  }
  if (c.has_distortion) {
    vpCameraParameters dist;
    dist.initPersProjWithDistortion(c.px, c.py, c.u0, c.v0, c.kud, c.kdu);
    if (parser.save(dist, path, c.name, c.width, c.height) != vpXmlParserCamera::SEQUENCE_OK) {
      error = "ViSP could not write the model with distortion";
      return false;
    }
  }
  return true;
}

}  // namespace fpr::io::internal
