// extrinsics.yaml: exact round trips, bad files named by key.
#include "fpr/io/extrinsics.h"

#include <gtest/gtest.h>

#include <fstream>
#include <numbers>

#include "../support/command.h"
#include "../support/marker_scenes.h"
#include "fpr/common/config.h"

namespace fpr::io {
namespace {

namespace fs = std::filesystem;

TEST(Extrinsics, WriteThenReadIsExactAndBadFilesNameTheKey) {
  std::mt19937 rng(2);
  Extrinsics e;
  e.X_BC = test::RandomMarkerPose(rng, 0.1, 40);
  e.X_PM = test::RandomMarkerPose(rng, 0.05, 10);
  const std::string path = test::TempPath("extrinsics.yaml");
  SaveExtrinsics(e, path);
  const Extrinsics r = LoadExtrinsics(path);
  EXPECT_LT((r.X_BC.matrix() - e.X_BC.matrix()).norm(), 1e-15);
  EXPECT_LT((r.X_PM.matrix() - e.X_PM.matrix()).norm(), 1e-15);
  std::ofstream(path) << "X_BC: {p: [0, 0, 0], q: [1, 0, 0, 0]}\nX_PM: {p: [0, 0], q: [1, 0, 0, 0]}\n";
  test::ExpectConfigError([&] { (void)LoadExtrinsics(path); }, "X_PM.p");
  std::ofstream(path) << "X_BC: {p: [0, 0, 0], q: [0, 0, 0, 0]}\nX_PM: {p: [0, 0, 0], q: [1, 0, 0, 0]}\n";
  test::ExpectConfigError([&] { (void)LoadExtrinsics(path); }, "unit norm");
  std::ofstream(path) << "X_BC: {p: [0, 0, 0], q: [1, 0, 0, 0]}\n";
  test::ExpectConfigError([&] { (void)LoadExtrinsics(path); }, "X_PM");
}

}  // namespace
}  // namespace fpr::io
