// Marker families and their printed patterns, against the published facts:
// each family's number of ids (AprilTag 3's and OpenCV's tables, and
// js-aruco2's for ARUCO_MIP_36h12), the corner order as printed, and a
// pattern's border and size in modules.
#include "fpr/vision/marker.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "fpr/common/config.h"

namespace fpr::vision {
namespace {

TEST(Marker, CornersRunTopLeftTopRightBottomRightBottomLeftAsPrinted) {
  const std::array<Eigen::Vector3d, 4> c = MarkerCornersInM(0.1);
  EXPECT_TRUE(c[0].isApprox(Eigen::Vector3d(-0.05, 0.05, 0)));
  EXPECT_TRUE(c[1].isApprox(Eigen::Vector3d(0.05, 0.05, 0)));
  EXPECT_TRUE(c[2].isApprox(Eigen::Vector3d(0.05, -0.05, 0)));
  EXPECT_TRUE(c[3].isApprox(Eigen::Vector3d(-0.05, -0.05, 0)));
  // Clockwise seen from the front (z out of the face): IPPE_SQUARE's order.
  EXPECT_LT((c[1] - c[0]).cross(c[2] - c[1]).z(), 0);
}

TEST(Marker, FamiliesHaveTheirPublishedSizesAndBackends) {
  const std::pair<const char*, int> sizes[] = {
      {"tag36h11", 587},          {"tag25h9", 35},           {"tag16h5", 30},
      {"tagStandard41h12", 2115}, {"aruco:DICT_4X4_50", 50}, {"aruco:DICT_6X6_250", 250},
      {"aruco:ARUCO_MIP_36h12", 250}};
  for (const auto& [family, size] : sizes) EXPECT_EQ(FamilySize(family), size) << family;
  EXPECT_EQ(BackendOf("tag36h11"), MarkerBackend::kAprilTag);
  EXPECT_EQ(BackendOf("aruco:DICT_6X6_250"), MarkerBackend::kAruco);
  EXPECT_EQ(BackendOf("aruco:ARUCO_MIP_36h12"), MarkerBackend::kAruco);
  EXPECT_EQ(PredefinedArucoDictionary("DICT_4X4_50"), 0);  // cv::aruco::DICT_4X4_50
  EXPECT_EQ(PredefinedArucoDictionary("DICT_5X5"), -1);
  const std::vector<std::string> known = KnownMarkerFamilies();
  for (const auto& [family, size] : sizes) {
    EXPECT_NE(std::find(known.begin(), known.end(), family), known.end()) << family;
  }
  EXPECT_TRUE(HasWhiteSurroundedBorder("tag36h11"));
  EXPECT_TRUE(HasWhiteSurroundedBorder("aruco:ARUCO_MIP_36h12"));
  EXPECT_FALSE(HasWhiteSurroundedBorder("tagStandard41h12"));
  EXPECT_FALSE(HasWhiteSurroundedBorder("tagCircle21h7"));
}

TEST(Marker, APatternIsItsBlackSquareInsideWhite) {
  for (const char* family : {"tag36h11", "aruco:ARUCO_MIP_36h12"}) {
    const MarkerBitmap b = MakeMarkerBitmap(MarkerSpec{family, 3, 0.1, ""}, 2);
    // tag36h11: 8 black + its white border 1 + quiet 2 each side; ArUco 6x6: 8 black + quiet 2.
    const int want_black = 8, want_modules = std::string(family) == "tag36h11" ? 14 : 12;
    EXPECT_EQ(b.black_modules, want_black) << family;
    EXPECT_EQ(b.modules, want_modules) << family;
    ASSERT_EQ(b.cells.size(), static_cast<std::size_t>(b.modules * b.modules));
    const int lo = (b.modules - b.black_modules) / 2, hi = lo + b.black_modules - 1;
    for (int k = lo; k <= hi; ++k) {  // the black square's outline
      EXPECT_EQ(b.At(lo, k), 0) << family;
      EXPECT_EQ(b.At(hi, k), 0) << family;
      EXPECT_EQ(b.At(k, lo), 0) << family;
      EXPECT_EQ(b.At(k, hi), 0) << family;
    }
    for (int k = 0; k < b.modules; ++k) {  // white all round it
      EXPECT_EQ(b.At(lo - 1, k), 255) << family;
      EXPECT_EQ(b.At(k, hi + 1), 255) << family;
    }
    // Two ids differ in their data cells.
    EXPECT_NE(MakeMarkerBitmap(MarkerSpec{family, 4, 0.1, ""}, 2).cells, b.cells) << family;
  }
}

TEST(Marker, UnknownFamiliesAndIdsAreConfigErrors) {
  EXPECT_THROW(BackendOf("tag36h12"), ConfigError);
  EXPECT_THROW(FamilySize("aruco:DICT_9X9_1"), ConfigError);
  EXPECT_THROW(MakeMarkerBitmap(MarkerSpec{"tag16h5", 30, 0.1, ""}), ConfigError);
  EXPECT_THROW(MakeMarkerBitmap(MarkerSpec{"tag16h5", -1, 0.1, ""}), ConfigError);
}

}  // namespace
}  // namespace fpr::vision
