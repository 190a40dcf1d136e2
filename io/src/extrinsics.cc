#include "fpr/io/extrinsics.h"

#include <fstream>

#include "fpr/io/csv.h"

namespace fpr::io {

std::string PoseToYaml(const Pose& X) {
  const PositionQuaternion pq = ToPositionQuaternion(X);
  const auto n = [](double v) { return CsvWriter::Num(v); };
  return "{p: [" + n(pq.p.x()) + ", " + n(pq.p.y()) + ", " + n(pq.p.z()) + "], q: [" + n(pq.q.w()) + ", " +
         n(pq.q.x()) + ", " + n(pq.q.y()) + ", " + n(pq.q.z()) + "]}";
}

Extrinsics LoadExtrinsics(const std::string& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.ExpectOnlyKeys({"X_BC", "X_PM", "calibration"});
  Extrinsics e;
  e.X_BC = root.Child("X_BC").AsPose();
  e.X_PM = root.Child("X_PM").AsPose();
  return e;
}

void SaveExtrinsics(const Extrinsics& e, const std::string& path, const std::string& calibration) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw ConfigError(path + ": cannot write extrinsics file");
  out << "# X_BC: camera C in the quadrotor body B; X_PM: marker M in the platform P (eq. 14).\n"
      << "# p in metres, q = [qw, qx, qy, qz].\n"
      << "X_BC: " << PoseToYaml(e.X_BC) << "\n"
      << "X_PM: " << PoseToYaml(e.X_PM) << "\n";
  if (!calibration.empty()) out << "calibration:\n" << calibration << (calibration.back() == '\n' ? "" : "\n");
  if (!out) throw ConfigError(path + ": write error");
}

}  // namespace fpr::io
