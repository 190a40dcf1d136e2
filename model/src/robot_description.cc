#include "fpr/model/robot_description.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>

#include "fpr/model/robot_model.h"

namespace fpr::model {

namespace {

// A physically valid inertia: symmetric, positive definite, and its principal
// moments satisfy the triangle inequality (MuJoCo rejects anything else, and so
// does nature).
Eigen::Matrix3d ParseInertia(const ConfigNode& node) {
  const Eigen::Matrix3d I = node.AsMatrix3();
  const double scale = I.cwiseAbs().maxCoeff();
  if (!((I - I.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale)) node.Fail("inertia matrix must be symmetric");
  const Eigen::Vector3d d = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(d.minCoeff() > 0.0)) node.Fail("inertia must be positive definite (all principal moments > 0)");
  // d is sorted ascending: the largest moment must not exceed the sum of the other two.
  if (d(2) > (d(0) + d(1)) * (1.0 + 1e-9)) {
    node.Fail("principal moments violate the triangle inequality (largest must be <= sum of the other two)");
  }
  return I;
}

// A scalar applying to every leg, or a list of n values.
std::vector<double> ParsePerLeg(const ConfigNode& node, int n, const Range& range) {
  if (node.IsScalar()) return std::vector<double>(static_cast<std::size_t>(n), node.AsDouble(range));
  if (!node.IsSequence()) node.Fail("expected a number or a list of " + std::to_string(n) + " numbers (one per leg)");
  if (node.Size() != static_cast<std::size_t>(n)) {
    node.Fail("expected " + std::to_string(n) + " values (one per leg), got " + std::to_string(node.Size()));
  }
  return node.AsDoubleList(range);
}

}  // namespace

double RobotDescription::TotalMass() const {
  return platform_mass + num_legs() * leg_mass + std::accumulate(quadrotor_mass.begin(), quadrotor_mass.end(), 0.0);
}

Eigen::Vector3d LegZeroDirection(const JointDescription& joint) {
  return joint.axis_P.cross(Eigen::Vector3d::UnitZ()).normalized();
}

namespace {

// A robot whose FKM (eq. 6) is singular where it starts flies nowhere: two
// joints at one place, or axes that leave a motion of the platform no leg
// can see. Refused when the file is read, not found in flight.
void RefuseSingularAtNominal(const RobotDescription& d, const std::string& source) {
  const RobotModel model(d);
  ModelWorkspace ws(model);
  model.ComputeKinematics(model.NominalConfiguration(), ws);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(ws.J);
  const double sigma_min = svd.singularValues().minCoeff();
  const double margin = std::max(d.singularity_margin, 1e-9 * svd.singularValues().maxCoeff());
  if (!(sigma_min > margin)) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.3g (singularity_margin %.3g)", sigma_min, d.singularity_margin);
    throw ConfigError(source +
                      ": the robot is singular at its nominal configuration: the smallest singular value "
                      "of the FKM Jacobian (eq. 4) is " +
                      std::string(buf) + "; check the joints' positions and axes (do two coincide?)");
  }
}

}  // namespace

RobotDescription ParseRobotDescription(const ConfigNode& root) {
  root.ExpectOnlyKeys({"format", "name", "platform", "joints", "leg", "quadrotors", "leg_angle_limits_deg",
                       "nominal_leg_angles_deg", "singularity_margin", "marker"});
  RobotDescription d;
  d.source = root.source();
  const std::string format = root.Child("format").AsEnum({"fpr-robot/1"});
  (void)format;
  d.name = root.GetString("name");

  const ConfigNode platform = root.Child("platform");
  platform.ExpectOnlyKeys({"mass", "inertia"});
  d.platform_mass = platform.GetDouble("mass", Range{0.0, 1000.0, true, false});
  d.platform_inertia_P = ParseInertia(platform.Child("inertia"));

  const ConfigNode joints = root.Child("joints");
  if (!joints.IsSequence()) joints.Fail("expected a list with one joint per leg");
  if (joints.Size() < 3) {
    joints.Fail("a flying parallel robot needs at least 3 legs, got " + std::to_string(joints.Size()));
  }
  for (std::size_t i = 0; i < joints.Size(); ++i) {
    const ConfigNode j = joints.At(i);
    j.ExpectOnlyKeys({"p_PA", "axis_P"});
    JointDescription joint;
    joint.p_PA = j.GetVector3("p_PA");
    if (const auto axis = j.OptionalChild("axis_P")) {
      const Eigen::Vector3d a = axis->AsVector3();
      if (!(a.norm() > 1e-9)) axis->Fail("revolute axis must be a non-zero vector");
      joint.axis_P = a.normalized();
    } else {
      // Default: tangent to the platform circle, z_P x r_i (docs/frames.md).
      const Eigen::Vector3d r(joint.p_PA.x(), joint.p_PA.y(), 0.0);
      if (!(r.norm() > 1e-9)) j.Fail("p_PA has no horizontal component, so axis_P must be given");
      joint.axis_P = Eigen::Vector3d::UnitZ().cross(r).normalized();
    }
    // sin(1 deg): the leg's zero direction axis x z_P is undefined for a vertical axis.
    if (joint.axis_P.cross(Eigen::Vector3d::UnitZ()).norm() < 0.01745) {
      j.Fail("axis_P must not be parallel to the platform normal z_P");
    }
    d.joints.push_back(joint);
  }
  const int n = d.num_legs();

  const ConfigNode leg = root.Child("leg");
  leg.ExpectOnlyKeys({"length", "mass", "com_distance", "inertia"});
  // Bounded: a 1e6 m leg is a unit typo, not a flying parallel robot.
  d.leg_length = leg.GetDouble("length", Range{0.0, 20.0, true, false});
  d.leg_mass = leg.GetDouble("mass", Range::Positive());
  d.leg_com_distance = leg.GetDouble("com_distance", Range::Closed(0.0, d.leg_length));
  d.leg_inertia_L = ParseInertia(leg.Child("inertia"));

  const ConfigNode quads = root.Child("quadrotors");
  quads.ExpectOnlyKeys({"mass", "thrust_min", "thrust_max", "thrust_model_factor"});
  d.quadrotor_mass = ParsePerLeg(quads.Child("mass"), n, Range::Positive());
  d.thrust_min = quads.GetDouble("thrust_min", Range::NonNegative());
  d.thrust_max = quads.GetDouble("thrust_max", Range{d.thrust_min, std::numeric_limits<double>::infinity(), true});
  // PX4's THR_MDL_FAC (its default, 0, is a linear curve when absent).
  if (quads.Has("thrust_model_factor"))
    d.thrust_model_factor = quads.GetDouble("thrust_model_factor", Range::Closed(0, 1));

  const ConfigNode limits = root.Child("leg_angle_limits_deg");
  const std::vector<double> lim = limits.AsDoubleList(Range::Open(0.0, 180.0), 2);
  if (!(lim[0] < lim[1])) limits.Fail("expected [min, max] with min < max");
  d.leg_angle_min = lim[0] * kDeg;
  d.leg_angle_max = lim[1] * kDeg;

  for (double a : ParsePerLeg(root.Child("nominal_leg_angles_deg"), n, Range::Open(0.0, 180.0))) {
    d.nominal_leg_angles.push_back(a * kDeg);
  }

  d.singularity_margin =
      root.Has("singularity_margin") ? root.GetDouble("singularity_margin", Range::NonNegative()) : 1e-3;

  if (const auto marker = root.OptionalChild("marker")) {
    marker->ExpectOnlyKeys({"family", "id", "size", "X_PM"});
    d.marker.family = marker->GetString("family");
    if (d.marker.family.empty()) marker->Child("family").Fail("marker family must not be empty");
    d.marker.id = static_cast<int>(marker->GetInt("id", 0, 1 << 20));
    d.marker.size = marker->GetDouble("size", Range::Positive());
    if (const auto X_PM = marker->OptionalChild("X_PM")) d.marker.X_PM = X_PM->AsPose();
  }
  RefuseSingularAtNominal(d, root.source());
  return d;
}

RobotDescription LoadRobotDescription(const std::string& path) {
  return ParseRobotDescription(ConfigNode::LoadFile(path));
}

RobotDescription RobotDescriptionFromYaml(const std::string& text, const std::string& source_name) {
  return ParseRobotDescription(ConfigNode::LoadString(text, source_name));
}

}  // namespace fpr::model
