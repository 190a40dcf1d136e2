// The relative-pose filter's settings file (data/filters/*.yaml,
// docs/formats.md), as fpr-replay and fpr-drone read it: every key optional,
// each checked against its range; `use_leg_joint` is the program's (whether
// to give the filter the leg's joint, from the robot file).
#pragma once

#include <string>

#include "fpr/common/config.h"
#include "fpr/common/pose.h"
#include "fpr/estimation/relative_pose_filter.h"

namespace fpr::apps {

inline estimation::RelativePoseFilterConfig LoadFilterConfig(const std::string& path,
                                                             estimation::RelativePoseFilterConfig c,
                                                             bool& use_leg_joint) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectOnlyKeys({"form", "estimate_gyro_bias", "position_random_walk", "rotation_random_walk",
                       "gyro_bias_random_walk", "initial_gyro_bias_sigma", "estimate_velocity", "use_leg_joint",
                       "velocity_random_walk", "velocity_position_random_walk", "initial_velocity_sigma",
                       "measurement_position_sigma", "measurement_rotation_sigma", "outlier_position_m",
                       "outlier_rotation_deg", "gate_chi2", "max_measurement_age_s", "lost_after_s"});
  if (root.Has("form")) {
    c.form = root.Child("form").AsEnum({"paper", "error_state"}) == "paper" ? estimation::FilterForm::kPaper
                                                                            : estimation::FilterForm::kErrorState;
  }
  if (root.Has("estimate_gyro_bias")) c.estimate_gyro_bias = root.Child("estimate_gyro_bias").AsBool();
  if (root.Has("estimate_velocity")) c.estimate_velocity = root.Child("estimate_velocity").AsBool();
  if (root.Has("use_leg_joint")) use_leg_joint = root.Child("use_leg_joint").AsBool();
  const auto num = [&](const char* key, double& v, const Range& r) {
    if (root.Has(key)) v = root.GetDouble(key, r);
  };
  num("position_random_walk", c.position_random_walk, Range::Positive());
  num("rotation_random_walk", c.rotation_random_walk, Range::Positive());
  num("gyro_bias_random_walk", c.gyro_bias_random_walk, Range::NonNegative());
  num("initial_gyro_bias_sigma", c.initial_gyro_bias_sigma, Range::NonNegative());
  num("velocity_random_walk", c.velocity_random_walk, Range::Positive());
  num("velocity_position_random_walk", c.velocity_position_random_walk, Range::NonNegative());
  num("initial_velocity_sigma", c.initial_velocity_sigma, Range::NonNegative());
  num("measurement_position_sigma", c.measurement_position_sigma, Range::NonNegative());
  num("measurement_rotation_sigma", c.measurement_rotation_sigma, Range::NonNegative());
  num("outlier_position_m", c.outlier_position_m, Range::Positive());
  double deg = c.outlier_rotation_rad / kDeg;
  num("outlier_rotation_deg", deg, Range::Open(0, 180));
  c.outlier_rotation_rad = deg * kDeg;
  num("gate_chi2", c.gate_chi2, Range::Positive());
  num("max_measurement_age_s", c.max_measurement_age_s, Range::Positive());
  num("lost_after_s", c.lost_after_s, Range::Positive());
  return c;
}

}  // namespace fpr::apps
