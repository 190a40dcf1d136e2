// Square fiducial markers: which family, which id, how big, and the module
// grid a printer (or the synthetic camera) draws. Frame M (docs/frames.md):
// origin at the centre of the black square, x right and y up as printed, z out of
// the printed face; `size` is the side of the black square in metres.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace fpr::vision {

enum class MarkerBackend { kAprilTag, kAruco };

struct MarkerSpec {
  // "tag36h11", "tag25h9", "tag16h5", "tag36h10", "tagCircle21h7", "tagCircle49h12",
  // "tagCustom48h12", "tagStandard41h12", "tagStandard52h13" (AprilTag), or
  // "aruco:DICT_6X6_250" and the other OpenCV predefined dictionaries, or
  // "aruco:ARUCO_MIP_36h12" (the paper's marker; built in from js-aruco2).
  std::string family = "tag36h11";
  int id = 0;
  double size = 0.109;  // m, side of the black square
  // An ArUco dictionary in OpenCV's readDictionary() YAML (nmarkers,
  // markersize, maxCorrectionBits, marker_0..: cells row by row from the
  // top-left, 1 = white). The family is then "aruco:NAME" with any NAME.
  std::string dictionary_file;
};

// The black square's corners in M for a marker of side `size`: top-left,
// top-right, bottom-right, bottom-left as printed (x right, y up, z = 0). The
// one definition of the corner order every detector, the pose and the
// renderer use (it is also the order IPPE_SQUARE requires).
std::array<Eigen::Vector3d, 4> MarkerCornersInM(double size);

// Backend of a family name (with a dictionary file: any "aruco:NAME"); throws
// ConfigError listing the known names.
MarkerBackend BackendOf(const std::string& family, const std::string& dictionary_file = "");
// OpenCV's cv::aruco::PREDEFINED_DICTIONARY_NAME of a predefined dictionary
// name ("DICT_4X4_50", ...; without the "aruco:" prefix), as an int so that
// this header needs no OpenCV; -1 for an unknown name.
int PredefinedArucoDictionary(const std::string& name);

// All built-in family names, for messages and tests.
std::vector<std::string> KnownMarkerFamilies();
// True when the black square is surrounded by white in the printed pattern
// (classic AprilTag families and every ArUco dictionary): its outer edge is then
// a clean dark-to-light step that RefineMarkerCorners can measure. False for
// tagStandard41h12 / 52h13, tagCustom48h12 (data bits outside the black square)
// and the circle families (no square border at all).
bool HasWhiteSurroundedBorder(const std::string& family, const std::string& dictionary_file = "");
// Number of ids in the family. Throws ConfigError naming the file and key for
// a bad dictionary file.
int FamilySize(const std::string& family, const std::string& dictionary_file = "");

// The printed pattern, one cell per module, row 0 at the top as printed.
// Includes a white quiet zone around the black square (see MakeMarkerBitmap).
struct MarkerBitmap {
  int modules = 0;                  // cells per side, quiet zone included
  int black_modules = 0;            // cells per side of the black square (centred)
  std::vector<std::uint8_t> cells;  // modules * modules, 0 = black, 255 = white

  std::uint8_t At(int row, int col) const { return cells[static_cast<std::size_t>(row * modules + col)]; }
};

// `quiet_zone` modules of white are added around the black square's own
// surroundings (AprilTag's white border, none for ArUco). Real markers are
// printed with a margin; OpenCV's ArUco detector misses about one frame in ten
// with a single module of white against a grey background.
// Throws ConfigError for an unknown family or an id outside the family.
MarkerBitmap MakeMarkerBitmap(const MarkerSpec& spec, int quiet_zone = 2);

}  // namespace fpr::vision
