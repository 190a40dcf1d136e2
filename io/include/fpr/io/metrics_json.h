// The keys of metrics.json that more than one tool writes (fpr-replay,
// fpr-sim; docs/estimation.md and docs/simulator.md list them).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "fpr/common/pose.h"

namespace fpr::io {

// A per-axis RMSE of a relative pose (the paper's Table 2: x, y, z in m;
// roll, pitch, yaw in rad, written in degrees) and its sample count:
// x/y/z_rmse_m, roll/pitch/yaw_rmse_deg, samples.
inline nlohmann::json PoseRmseJson(const Eigen::Matrix<double, 6, 1>& rmse, int samples) {
  return {{"x_rmse_m", rmse(0)},
          {"y_rmse_m", rmse(1)},
          {"z_rmse_m", rmse(2)},
          {"roll_rmse_deg", rmse(3) / kDeg},
          {"pitch_rmse_deg", rmse(4) / kDeg},
          {"yaw_rmse_deg", rmse(5) / kDeg},
          {"samples", samples}};
}

// The kinds of value a key may hold in a file we read.
enum class JsonKind { kString, kBool, kNumber, kObject, kArray, kStringArray };

// Checks, at any depth of `j`, each key whose kind `kind_of` knows, and
// throws ConfigError naming `file`, the key's JSON pointer and both kinds:
//   "runs/s1/metrics.json: key '/drones/0/detection_rate' must be a number, not a string ("x")".
// null stands for a number (nlohmann writes a NaN as null); other keys are
// not checked. Why not nlohmann's own JSON_DIAGNOSTICS, which names the
// pointer in its type errors: GCC 12-14 warn falsely inside it
// (-Warray-bounds; nlohmann/json#3808, #4819, which the library will not
// work around), which would stop every -Werror build and litter a user's.
void CheckJsonKinds(const nlohmann::json& j, const std::string& file,
                    const std::function<std::optional<JsonKind>(std::string_view key)>& kind_of);

// The kinds of metrics.json's keys (fpr-sim, fpr-sitl, fpr-replay write it;
// fpr-report and fpr-study merge read it): names (scenario, controller,
// estimation), yes/no (crashed, success), numbers (seed, drone, samples, and
// every key with a unit or count in its name: _m, _deg, _n, _s, _rate,
// _factor, _steps, _fraction), the per-drone objects and the drones array.
std::optional<JsonKind> MetricsKeyKind(std::string_view key);
inline void CheckMetricsJson(const nlohmann::json& m, const std::string& file) {
  CheckJsonKinds(m, file, MetricsKeyKind);
}

}  // namespace fpr::io
