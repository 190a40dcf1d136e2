// ArUco dictionaries beyond OpenCV 4.6's predefined ones: the build-generated
// ARUCO_MIP_36h12 and user files in OpenCV's readDictionary() YAML.
#pragma once

#include <opencv2/aruco.hpp>
#include <string>

namespace fpr::vision::internal {

// Generated at build time from js-aruco2 (vision/dictionaries/from_js_aruco2.js).
extern const char kArucoMip36h12Yaml[];

// The dictionary of an "aruco:" family: from `dictionary_file` when it is not
// empty, else predefined or embedded. Throws ConfigError naming the file and key.
cv::Ptr<cv::aruco::Dictionary> ArucoDictionary(const std::string& family, const std::string& dictionary_file);
cv::Ptr<cv::aruco::Dictionary> LoadArucoDictionaryFile(const std::string& file);

}  // namespace fpr::vision::internal
