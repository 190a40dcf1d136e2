#include "fpr/io/extrinsics.h"

#include <fstream>

#include "fpr/io/csv.h"
#include "fpr/io/output.h"

namespace fpr::io {

std::string PoseToYaml(const Pose& X) {
  const PositionQuaternion pq = ToPositionQuaternion(X);
  const auto n = [](double v) { return CsvWriter::Num(v); };
  return "{p: [" + n(pq.p.x()) + ", " + n(pq.p.y()) + ", " + n(pq.p.z()) + "], q: [" + n(pq.q.w()) + ", " +
         n(pq.q.x()) + ", " + n(pq.q.y()) + ", " + n(pq.q.z()) + "]}";
}

Extrinsics LoadExtrinsics(const std::string& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectOnlyKeys({"X_BC", "X_PM", "X_PT", "calibration"});
  if (root.Has("X_PT") && !root.Has("X_PM")) {
    throw ConfigError(path +
                      ": a board calibration (X_BC and X_PT, the board in the platform), not the marker's X_PM: run "
                      "fpr-calibrate handeye --hold-bc " +
                      path + " on a dataset of the marker");
  }
  Extrinsics e;
  e.X_BC = root.Child("X_BC").AsPose();
  e.X_PM = root.Child("X_PM").AsPose();
  return e;
}

Pose LoadCameraInBody(const std::string& path) { return ConfigNode::LoadFile(path).Child("X_BC").AsPose(); }

namespace {

void Save(const std::string& path, const std::string& poses, const std::string& calibration) {
  std::string text = poses;
  if (!calibration.empty()) text += "calibration:\n" + calibration + (calibration.back() == '\n' ? "" : "\n");
  WriteFileAtomically(path, text);
}

}  // namespace

void SaveExtrinsics(const Extrinsics& e, const std::string& path, const std::string& calibration) {
  Save(path,
       "# X_BC: camera C in the quadrotor body B; X_PM: marker M in the platform P (eq. 14).\n"
       "# p in metres, q = [qw, qx, qy, qz].\n"
       "X_BC: " +
           PoseToYaml(e.X_BC) + "\nX_PM: " + PoseToYaml(e.X_PM) + "\n",
       calibration);
}

void SaveBoardExtrinsics(const Pose& X_BC, const Pose& X_PT, const std::string& path, const std::string& calibration) {
  Save(path,
       "# A board calibration: X_BC, camera C in the quadrotor body B; X_PT, the board T in the platform P.\n"
       "# Not a flight file (no X_PM): fpr-calibrate handeye --hold-bc THIS on the marker's dataset gives it.\n"
       "# p in metres, q = [qw, qx, qy, qz].\n"
       "X_BC: " +
           PoseToYaml(X_BC) + "\nX_PT: " + PoseToYaml(X_PT) + "\n",
       calibration);
}

}  // namespace fpr::io
