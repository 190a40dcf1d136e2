// ARUCO_MIP_36h12, the paper's marker: the build generates it from js-aruco2's
// codes (vision/dictionaries/from_js_aruco2.js). The bit order is proved three
// ways: the codes parsed here from js-aruco2's source by a second, independent
// conversion; rendered ids read back by our detector in every rotation; and
// js-aruco2's own detector, run with Node.js, reading the same ids with the
// same corner order on the same rendered images.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "../support/command.h"
#include "../support/marker_scenes.h"
#include "fpr/common/config.h"
#include "fpr/synth/marker_renderer.h"
#include "fpr/vision/marker.h"
#include "fpr/vision/marker_detector.h"

namespace fpr::vision {
namespace {

constexpr const char* kMip = "aruco:ARUCO_MIP_36h12";

// The 36 cells of `id` as printed, row by row from the top-left, 1 = white,
// read off the rendered bitmap (quiet zone and black border skipped).
std::string BitmapCells(const MarkerSpec& spec) {
  const MarkerBitmap bm = MakeMarkerBitmap(spec, 0);
  std::string cells;
  for (int r = 1; r + 1 < bm.modules; ++r) {
    for (int c = 1; c + 1 < bm.modules; ++c) cells += bm.At(r, c) ? '1' : '0';
  }
  return cells;
}

// js-aruco2's code list for ARUCO_MIP_36h12, parsed from its source text.
std::vector<std::uint64_t> JsAruco2Codes() {
  std::ifstream in(std::string(FPR_JS_ARUCO2_DIR) + "/src/aruco.js");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find("ARUCO_MIP_36h12:");
  const std::size_t open = text.find('[', at);
  const std::size_t close = text.find(']', open);
  if (at == std::string::npos || open == std::string::npos || close == std::string::npos) return {};
  const std::string list = text.substr(open + 1, close - open - 1);
  std::vector<std::uint64_t> codes;
  const std::regex hex("0x([0-9a-fA-F]+)");
  for (auto it = std::sregex_iterator(list.begin(), list.end(), hex); it != std::sregex_iterator(); ++it) {
    codes.push_back(std::stoull((*it)[1].str(), nullptr, 16));
  }
  return codes;
}

TEST(ArucoMip36h12, PrintedCellsAreJsAruco2sCodesMostSignificantBitFirst) {
  const std::vector<std::uint64_t> codes = JsAruco2Codes();
  ASSERT_EQ(codes.size(), 250u);
  EXPECT_EQ(FamilySize(kMip), 250);
  for (int id = 0; id < 250; ++id) {
    std::string expected;
    for (int bit = 35; bit >= 0; --bit) expected += ((codes[static_cast<std::size_t>(id)] >> bit) & 1u) ? '1' : '0';
    ASSERT_EQ(BitmapCells({kMip, id, 0.1, ""}), expected) << "id " << id;
  }
}

TEST(ArucoMip36h12, RenderedIdsReadBackWithTheirCornersInEveryRotation) {
  const CameraModel cam = test::ShippedCamera();
  const auto detector = MarkerDetector::Create(kMip, cam);
  std::mt19937 rng(11);
  int frames = 0;
  for (int id : {0, 1, 2, 77, 123, 200, 249}) {
    synth::MarkerRenderer renderer(cam, MakeMarkerBitmap({kMip, id, 0.109, ""}), 0.109);
    for (int quarter = 0; quarter < 4; ++quarter) {
      // The marker turned by a quarter turn about its normal each time.
      Pose X = test::RandomMarkerPose(rng, 0.7, 25);
      X.linear() = X.linear() * Eigen::AngleAxisd(quarter * std::numbers::pi / 2, Eigen::Vector3d::UnitZ());
      synth::RenderOptions o;
      o.noise_sigma = 3;
      o.seed = static_cast<unsigned>(id * 4 + quarter);
      const auto found = detector->Detect(renderer.Render(X, o));
      ASSERT_EQ(found.size(), 1u) << "id " << id << " quarter " << quarter;
      EXPECT_EQ(found[0].id, id);
      const auto truth = renderer.ProjectCorners(X);
      for (int k = 0; k < 4; ++k) EXPECT_LT((found[0].corners[k] - (*truth)[k]).norm(), 0.3) << "corner " << k;
      ++frames;
    }
  }
  EXPECT_EQ(frames, 28);
}

void WritePgm(const std::string& path, const cv::Mat& gray) {
  std::ofstream out(path, std::ios::binary);
  out << "P5\n" << gray.cols << " " << gray.rows << "\n255\n";
  for (int r = 0; r < gray.rows; ++r) out.write(reinterpret_cast<const char*>(gray.ptr(r)), gray.cols);
}

TEST(ArucoMip36h12, JsAruco2sOwnDetectorAgreesOnIdsAndCornerOrder) {
  const CameraModel cam = test::ShippedCamera();
  const auto detector = MarkerDetector::Create(kMip, cam);
  std::mt19937 rng(5);
  std::vector<std::string> files;
  std::vector<MarkerDetection> ours;
  const int ids[] = {0, 3, 17, 42, 99, 128, 180, 211, 230, 249};
  for (std::size_t i = 0; i < std::size(ids); ++i) {
    synth::MarkerRenderer renderer(cam, MakeMarkerBitmap({kMip, ids[i], 0.109, ""}), 0.109);
    synth::RenderOptions o;
    o.noise_sigma = 2;
    o.seed = i;
    // Close and moderately tilted: js-aruco2 reads cells on a coarse 49 px warp.
    const cv::Mat img = renderer.Render(test::RandomMarkerPose(rng, 0.45, 20), o);
    const auto found = detector->Detect(img);
    ASSERT_EQ(found.size(), 1u);
    ours.push_back(found[0]);
    files.push_back(test::TempPath("mip_" + std::to_string(i) + ".pgm"));
    WritePgm(files.back(), img);
  }
  std::string cmd = std::string("\"") + FPR_NODE_EXECUTABLE + "\" \"" + FPR_SOURCE_DIR +
                    "/tests/vision/js_aruco2_detect.js\" \"" + FPR_JS_ARUCO2_DIR + "\" ARUCO_MIP_36h12";
  for (const std::string& f : files) cmd += " " + f;
  const test::CommandResult r = test::RunCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json js = nlohmann::json::parse(r.out);
  ASSERT_EQ(js.size(), files.size());
  for (std::size_t i = 0; i < files.size(); ++i) {
    // js-aruco2 accepts any code within Hamming distance 11 of a marker (its
    // tau of 12), so it also reports patches of the code itself as markers at
    // distance ~10; only its detections within the code's correction capacity
    // (5 bits) are compared.
    std::vector<nlohmann::json> confident;
    for (const auto& m : js[i]["markers"]) {
      if (m["distance"].get<int>() <= 5) confident.push_back(m);
    }
    ASSERT_EQ(confident.size(), 1u) << files[i] << ": " << js[i].dump();
    const auto& m = confident[0];
    EXPECT_EQ(m["id"].get<int>(), ours[i].id) << files[i];
    EXPECT_EQ(m["distance"].get<int>(), 0) << files[i];
    // js-aruco2 reports integer contour corners in the same order as ours:
    // top-left, top-right, bottom-right, bottom-left of the printed marker.
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d theirs(m["corners"][k][0].get<double>(), m["corners"][k][1].get<double>());
      EXPECT_LT((theirs - ours[i].corners[k]).norm(), 2.0) << files[i] << " corner " << k;
    }
  }
}

TEST(ArucoDictionaryFile, TheGeneratedYamlLoadsUnderAnyName) {
  const CameraModel cam = test::ShippedCamera();
  DetectorOptions options;
  options.dictionary_file = FPR_ARUCO_MIP_36H12_YAML;
  const auto from_file = MarkerDetector::Create("aruco:my_markers", cam, options);
  const MarkerSpec spec{"aruco:my_markers", 42, 0.109, FPR_ARUCO_MIP_36H12_YAML};
  EXPECT_EQ(FamilySize(spec.family, spec.dictionary_file), 250);
  EXPECT_EQ(BitmapCells(spec), BitmapCells({kMip, 42, 0.109, ""}));
  synth::MarkerRenderer renderer(cam, MakeMarkerBitmap(spec), spec.size);
  std::mt19937 rng(3);
  const auto found = from_file->Detect(renderer.Render(test::RandomMarkerPose(rng, 0.8, 30)));
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].id, 42);
}

std::string WriteDictionary(const std::string& name, const std::string& body) {
  const std::string path = test::TempPath(name);
  std::ofstream(path) << "%YAML:1.0\n---\n" << body;
  return path;
}

void ExpectConfigError(const std::string& file, const std::string& needle) {
  DetectorOptions options;
  options.dictionary_file = file;
  try {
    MarkerDetector::Create("aruco:custom", test::ShippedCamera(), options);
    ADD_FAILURE() << "no error for " << file;
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(ArucoDictionaryFile, BadFilesNameTheFileAndTheKey) {
  ExpectConfigError("/no/such/dictionary.yml", "no such dictionary file");
  ExpectConfigError(WriteDictionary("garbage.yml", "[unclosed: {\n"), "not a readable");
  ExpectConfigError(WriteDictionary("no_count.yml", "markersize: 2\nmaxCorrectionBits: 0\nmarker_0: \"1001\"\n"),
                    "'nmarkers'");
  ExpectConfigError(WriteDictionary("short.yml",
                                    "nmarkers: 2\nmarkersize: 2\nmaxCorrectionBits: 0\nmarker_0: \"1001\"\n"
                                    "marker_1: \"100\"\n"),
                    "'marker_1'");
  ExpectConfigError(
      WriteDictionary("missing.yml", "nmarkers: 2\nmarkersize: 2\nmaxCorrectionBits: 0\nmarker_0: \"1001\"\n"),
      "'marker_1'");
  ExpectConfigError(
      WriteDictionary("letters.yml", "nmarkers: 1\nmarkersize: 2\nmaxCorrectionBits: 0\nmarker_0: \"10a1\"\n"),
      "'marker_0'");
  // A dictionary file with an AprilTag family name is a contradiction.
  DetectorOptions options;
  options.dictionary_file = FPR_ARUCO_MIP_36H12_YAML;
  EXPECT_THROW(MarkerDetector::Create("tag36h11", test::ShippedCamera(), options), ConfigError);
}

}  // namespace
}  // namespace fpr::vision
