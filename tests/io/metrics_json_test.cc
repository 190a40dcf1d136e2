// io::CheckJsonKinds / CheckMetricsJson: a key of the wrong kind is named by
// its JSON pointer, at any depth; null stands for a NaN; keys it does not
// know pass; what fpr-sim writes passes.
#include "fpr/io/metrics_json.h"

#include <gtest/gtest.h>

#include "fpr/common/config.h"

namespace {

using fpr::io::CheckMetricsJson;
using nlohmann::json;

std::string ErrorOf(const json& j) {
  try {
    CheckMetricsJson(j, "run/metrics.json");
  } catch (const fpr::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(MetricsJson, AWrongKindIsNamedByItsPointerAtAnyDepth) {
  EXPECT_EQ(ErrorOf(json::parse(R"({"roll_rmse_deg": "x"})")),
            "run/metrics.json: key '/roll_rmse_deg' must be a number, not string (\"x\")");
  EXPECT_EQ(ErrorOf(json::parse(R"({"drones": [{"drone": 0}, {"drone": 1, "detection_rate": [1]}]})")),
            "run/metrics.json: key '/drones/1/detection_rate' must be a number, not array ([1])");
  EXPECT_EQ(ErrorOf(json::parse(R"({"drones": [{"relative_pose_raw": {"x_rmse_m": true}}]})")),
            "run/metrics.json: key '/drones/0/relative_pose_raw/x_rmse_m' must be a number, not boolean (true)");
  EXPECT_EQ(ErrorOf(json::parse(R"({"crashed": 0})")),
            "run/metrics.json: key '/crashed' must be true or false, not number (0)");
  EXPECT_EQ(ErrorOf(json::parse(R"({"drones": {"0": {}}})")),
            "run/metrics.json: key '/drones' must be an array, not object ({\"0\":{}})");
  // A long value is cut in the message.
  const std::string err = ErrorOf(json{{"scenario", std::vector<int>(100, 7)}});
  EXPECT_NE(err.find("must be a string, not array ([7,7,7"), std::string::npos) << err;
  EXPECT_LT(err.size(), 140u) << err;
  // RFC 6901 escaping in the pointer.
  EXPECT_EQ(ErrorOf(json{{"a/b~c", {{"seed", "one"}}}}),
            "run/metrics.json: key '/a~1b~0c/seed' must be a number, not string (\"one\")");
}

TEST(MetricsJson, NullUnknownKeysAndARealRunPass) {
  EXPECT_EQ(ErrorOf(json::parse(R"({"roll_rmse_deg": null, "force_est_source": "setpoints.csv", "notes": [1, "a"]})")),
            "");
  const json run = json::parse(R"({
    "scenario": "hover", "controller": "decentralized", "estimation": "vision", "seed": 1,
    "duration_s": 3.0, "metrics_from_s": 2.0, "crashed": false, "realtime_factor": 11.2,
    "roll_rmse_deg": 0.8, "pitch_rmse_deg": 0.7, "leg_angle_rmse_deg": 1.4, "pos_err_rmse_m": 0.09,
    "drones": [{"drone": 0, "detection_rate": 0.99, "failsafe_steps": 0, "stale_peer_steps": 3,
                "relative_pose_raw": {"x_rmse_m": 0.004, "roll_rmse_deg": 0.2, "samples": 40},
                "attitude_tracking": {"roll_rmse_deg": 0.5}}],
    "target": [0, 0, 1], "success": true})");
  EXPECT_EQ(ErrorOf(run), "");
  EXPECT_EQ(ErrorOf(json::array()), "");  // not an object: the caller's check, not this one's
}

}  // namespace
