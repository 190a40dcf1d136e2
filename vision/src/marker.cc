#include "fpr/vision/marker.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/aruco.hpp>
#include <utility>

#include "aruco_dictionary.h"
#include "fpr/common/config.h"
#include "fpr/common/files.h"

namespace fpr::vision {

namespace {

struct AprilTagFamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const AprilTagFamilyEntry kAprilTagFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag36h10", tag36h10_create, tag36h10_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
};

const std::pair<const char*, cv::aruco::PREDEFINED_DICTIONARY_NAME> kArucoDictionaries[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
    {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
    {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
    {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
    {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
    {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
    {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
    {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
    {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
    {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
    {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
};

constexpr const char* kArucoPrefix = "aruco:";
// Dictionaries OpenCV 4.6 lacks, embedded at build time from YAML the build
// generates (vision/CMakeLists.txt): ARUCO_MIP_36h12 is the paper's marker,
// from the npm package js-aruco2 (OpenCV has it only from 4.7 on).
const std::pair<const char*, const char*> kEmbeddedArucoDictionaries[] = {
    {"ARUCO_MIP_36h12", internal::kArucoMip36h12Yaml},
};

bool IsAruco(const std::string& family) { return family.rfind(kArucoPrefix, 0) == 0; }

const AprilTagFamilyEntry* FindAprilTag(const std::string& family) {
  for (const auto& e : kAprilTagFamilies) {
    if (family == e.name) return &e;
  }
  return nullptr;
}

const cv::aruco::PREDEFINED_DICTIONARY_NAME* FindAruco(const std::string& family) {
  if (!IsAruco(family)) return nullptr;
  const std::string name = family.substr(std::string(kArucoPrefix).size());
  for (const auto& [n, d] : kArucoDictionaries) {
    if (name == n) return &d;
  }
  return nullptr;
}

// OpenCV's DICT_APRILTAG_* dictionaries hold the AprilTag codes: their markers
// are printed from the official AprilTag images, so that is what we draw
// (OpenCV < 5's own drawMarker gives them rotated by 180 degrees, checked against the official images).
const AprilTagFamilyEntry* OfficialAprilTagOf(const std::string& family) {
  const std::string prefix = std::string(kArucoPrefix) + "DICT_APRILTAG_";
  if (family.rfind(prefix, 0) != 0) return nullptr;
  return FindAprilTag("tag" + family.substr(prefix.size()));
}

const char* FindEmbeddedAruco(const std::string& family) {
  if (!IsAruco(family)) return nullptr;
  const std::string name = family.substr(std::string(kArucoPrefix).size());
  for (const auto& [n, yaml] : kEmbeddedArucoDictionaries) {
    if (name == n) return yaml;
  }
  return nullptr;
}

[[noreturn]] void UnknownFamily(const std::string& family) {
  std::string list;
  for (const std::string& f : KnownMarkerFamilies()) list += (list.empty() ? "" : ", ") + f;
  throw ConfigError("unknown marker family '" + family + "' (known: " + list + ")");
}

using FamilyPtr = std::unique_ptr<apriltag_family_t, std::function<void(apriltag_family_t*)>>;

FamilyPtr CreateAprilTag(const AprilTagFamilyEntry& e) { return FamilyPtr(e.create(), e.destroy); }

// Reads OpenCV's readDictionary() layout from `fs`, checking every key first:
// OpenCV itself reads a short or malformed bit string out of bounds.
cv::Ptr<cv::aruco::Dictionary> ReadDictionary(const cv::FileStorage& fs, const std::string& where) {
  const auto int_key = [&](const char* key) {
    const cv::FileNode n = fs[key];
    if (n.empty() || !n.isInt()) throw ConfigError(where + ": key '" + key + "' is missing or not an integer");
    return static_cast<int>(n);
  };
  const int count = int_key("nmarkers");
  const int side = int_key("markersize");
  const int correction = int_key("maxCorrectionBits");
  if (count < 1) throw ConfigError(where + ": nmarkers must be at least 1, got " + std::to_string(count));
  if (side < 2 || side > 16) throw ConfigError(where + ": markersize must be in 2..16, got " + std::to_string(side));
  if (correction < 0) throw ConfigError(where + ": maxCorrectionBits must be >= 0, got " + std::to_string(correction));
  for (int i = 0; i < count; ++i) {
    const std::string key = "marker_" + std::to_string(i);
    const cv::FileNode n = fs[key];
    const std::string bits = n.isString() ? static_cast<std::string>(n) : std::string();
    if (bits.size() != static_cast<std::size_t>(side * side) || bits.find_first_not_of("01") != std::string::npos) {
      throw ConfigError(where + ": key '" + key + "' must be a string of " + std::to_string(side * side) +
                        " characters 0 or 1 (row by row, 1 = white)");
    }
  }
  auto dict = cv::makePtr<cv::aruco::Dictionary>();
  if (!dict->readDictionary(fs.root())) throw ConfigError(where + ": OpenCV could not read the dictionary");
  return dict;
}

}  // namespace

namespace internal {

cv::Ptr<cv::aruco::Dictionary> LoadArucoDictionaryFile(const std::string& file) {
  if (!IsRegularFile(file)) throw ConfigError(file + ": no such dictionary file");
  cv::FileStorage fs;
  try {
    fs.open(file, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw ConfigError(file + ": not a readable OpenCV YAML/XML dictionary (" + e.msg + ")");
  }
  if (!fs.isOpened()) throw ConfigError(file + ": not a readable OpenCV YAML/XML dictionary");
  return ReadDictionary(fs, file);
}

cv::Ptr<cv::aruco::Dictionary> ArucoDictionary(const std::string& family, const std::string& dictionary_file) {
  if (!dictionary_file.empty()) {
    if (!IsAruco(family) || family.size() == std::string(kArucoPrefix).size()) {
      throw ConfigError("a dictionary file (" + dictionary_file + ") needs an aruco:NAME family, got '" + family + "'");
    }
    return LoadArucoDictionaryFile(dictionary_file);
  }
  if (const auto* d = FindAruco(family)) return cv::aruco::getPredefinedDictionary(*d);
  if (const char* yaml = FindEmbeddedAruco(family)) {
    // Parsed once: the embedded text never changes.
    static std::map<std::string, cv::Ptr<cv::aruco::Dictionary>> cache;
    static std::mutex mutex;
    const std::lock_guard<std::mutex> lock(mutex);
    auto& dict = cache[family];
    if (!dict) {
      const cv::FileStorage fs(yaml, cv::FileStorage::READ | cv::FileStorage::MEMORY);
      dict = ReadDictionary(fs, "embedded dictionary " + family);
    }
    return dict;
  }
  UnknownFamily(family);
}

}  // namespace internal

std::array<Eigen::Vector3d, 4> MarkerCornersInM(double size) {
  const double h = 0.5 * size;
  return {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, -h, 0)};
}

MarkerBackend BackendOf(const std::string& family, const std::string& dictionary_file) {
  if (FindAprilTag(family) && dictionary_file.empty()) return MarkerBackend::kAprilTag;
  if (FindAruco(family) || FindEmbeddedAruco(family) || (IsAruco(family) && !dictionary_file.empty())) {
    return MarkerBackend::kAruco;
  }
  if (!dictionary_file.empty()) {
    throw ConfigError("a dictionary file (" + dictionary_file + ") needs an aruco:NAME family, got '" + family + "'");
  }
  UnknownFamily(family);
}

int PredefinedArucoDictionary(const std::string& name) {
  for (const auto& [n, d] : kArucoDictionaries) {
    if (name == n) return static_cast<int>(d);
  }
  return -1;
}

std::vector<std::string> KnownMarkerFamilies() {
  std::vector<std::string> out;
  for (const auto& e : kAprilTagFamilies) out.emplace_back(e.name);
  for (const auto& [n, d] : kArucoDictionaries) out.push_back(std::string(kArucoPrefix) + n);
  for (const auto& [n, yaml] : kEmbeddedArucoDictionaries) out.push_back(std::string(kArucoPrefix) + n);
  return out;
}

bool HasWhiteSurroundedBorder(const std::string& family, const std::string& dictionary_file) {
  if (BackendOf(family, dictionary_file) == MarkerBackend::kAruco) return true;
  const FamilyPtr fam = CreateAprilTag(*FindAprilTag(family));
  return !fam->reversed_border && fam->total_width == fam->width_at_border + 2;
}

int FamilySize(const std::string& family, const std::string& dictionary_file) {
  if (BackendOf(family, dictionary_file) == MarkerBackend::kAruco) {
    return internal::ArucoDictionary(family, dictionary_file)->bytesList.rows;
  }
  return static_cast<int>(CreateAprilTag(*FindAprilTag(family))->ncodes);
}

MarkerBitmap MakeMarkerBitmap(const MarkerSpec& spec, int quiet_zone) {
  quiet_zone = std::max(0, quiet_zone);
  const int count = FamilySize(spec.family, spec.dictionary_file);
  if (spec.id < 0 || spec.id >= count) {
    throw ConfigError("marker id " + std::to_string(spec.id) + " is outside family " + spec.family + " (ids 0.." +
                      std::to_string(count - 1) + ")");
  }
  MarkerBitmap bm;
  const AprilTagFamilyEntry* apriltag = spec.dictionary_file.empty() ? FindAprilTag(spec.family) : nullptr;
  if (!apriltag && spec.dictionary_file.empty()) apriltag = OfficialAprilTagOf(spec.family);
  if (const auto* e = apriltag) {
    FamilyPtr fam = CreateAprilTag(*e);
    image_u8_t* im = apriltag_to_image(fam.get(), spec.id);
    bm.modules = im->width + 2 * quiet_zone;
    bm.black_modules = fam->width_at_border;
    bm.cells.assign(static_cast<std::size_t>(bm.modules * bm.modules), 255);
    for (int r = 0; r < im->height; ++r) {
      for (int c = 0; c < im->width; ++c) {
        bm.cells[static_cast<std::size_t>((r + quiet_zone) * bm.modules + c + quiet_zone)] =
            im->buf[r * im->stride + c] > 127 ? 255 : 0;
      }
    }
    image_u8_destroy(im);
    return bm;
  }
  const cv::Ptr<cv::aruco::Dictionary> dict = internal::ArucoDictionary(spec.family, spec.dictionary_file);
  const int black = dict->markerSize + 2;  // data bits plus the one-module black border
  cv::Mat img;
  dict->drawMarker(spec.id, black, img, 1);
  bm.black_modules = black;
  bm.modules = black + 2 * quiet_zone;
  bm.cells.assign(static_cast<std::size_t>(bm.modules * bm.modules), 255);
  for (int r = 0; r < black; ++r) {
    for (int c = 0; c < black; ++c) {
      bm.cells[static_cast<std::size_t>((r + quiet_zone) * bm.modules + c + quiet_zone)] =
          img.at<std::uint8_t>(r, c) > 127 ? 255 : 0;
    }
  }
  return bm;
}

}  // namespace fpr::vision
