// The calibrated fixed transforms of eq. 14, X_BC (camera in the quadrotor
// body) and X_PM (marker in the platform), in extrinsics.yaml (docs/formats.md): each as {p: [x, y, z], q: [qw, qx, qy,
// qz]}. Calibration adds an optional `calibration` map (residuals, covariances) that readers keep as text.
#pragma once

#include <string>

#include "fpr/common/config.h"
#include "fpr/common/pose.h"

namespace fpr::io {

struct Extrinsics {
  Pose X_BC = Pose::Identity();
  Pose X_PM = Pose::Identity();
};

// Throws ConfigError naming the file, line and key; a board calibration's
// file (X_BC and X_PT, no X_PM) is refused with what to run for X_PM.
Extrinsics LoadExtrinsics(const std::string& path);
// X_BC alone, from either kind of file.
Pose LoadCameraInBody(const std::string& path);
// Throws ConfigError when the file cannot be written. `calibration`, when
// not empty, is written under a `calibration:` key as given (YAML lines, each
// indented by two spaces): the residuals and covariances of a calibration.
void SaveExtrinsics(const Extrinsics& extrinsics, const std::string& path, const std::string& calibration = "");
// A board calibration's file: X_BC and X_PT (the board T in the platform),
// which is not the marker's X_PM: the flight needs a marker calibration with
// this X_BC held (fpr-calibrate handeye --hold-bc).
void SaveBoardExtrinsics(const Pose& X_BC, const Pose& X_PT, const std::string& path,
                         const std::string& calibration = "");

// A pose as one YAML flow map {p: [..], q: [qw, qx, qy, qz]} (ConfigNode::AsPose
// reads it), with round-trip precision.
std::string PoseToYaml(const Pose& X);

}  // namespace fpr::io
