// The robot description: geometry and inertia of a flying parallel robot, read
// from data/robots/*.yaml (format fpr-robot/1, documented in docs/robot-file.md).
//
// Frames follow docs/frames.md: P is the platform frame (origin at the platform's
// centre of mass, z normal to the platform, x towards joint A_1), L_i the frame of
// leg i (origin at A_i, x along the leg towards B_i, y along the revolute axis).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "fpr/common/config.h"
#include "fpr/common/pose.h"

namespace fpr::model {

// Standard gravity along -z of W (m/s^2).
inline constexpr double kGravity = 9.81;

struct JointDescription {
  Eigen::Vector3d p_PA = Eigen::Vector3d::Zero();     // revolute joint centre A_i in P
  Eigen::Vector3d axis_P = Eigen::Vector3d::UnitY();  // unit revolute axis y_Li in P
};

// The fiducial marker under the platform (the vision issue reads it).
struct MarkerDescription {
  std::string family = "aruco:ARUCO_MIP_36h12";
  int id = 0;
  double size = 0.109;           // side of the black square, m
  Pose X_PM = Pose::Identity();  // nominal marker pose in P; calibration refines it
};

struct RobotDescription {
  std::string name;
  std::string source;  // file it came from, for messages

  std::vector<JointDescription> joints;  // one per leg, n >= 3

  // Legs are identical: rigid bodies hinged at A_i.
  double leg_length = 0.0;                                  // |A_i B_i|, m
  double leg_mass = 0.0;                                    // kg
  double leg_com_distance = 0.0;                            // centre of mass on the leg's x axis, m from A_i
  Eigen::Matrix3d leg_inertia_L = Eigen::Matrix3d::Zero();  // about the leg's centre of mass, in L, kg m^2

  double platform_mass = 0.0;                                    // kg
  Eigen::Matrix3d platform_inertia_P = Eigen::Matrix3d::Zero();  // about P's origin (its CoM), in P

  // Quadrotors are point masses at B_i in the model: the spherical joint at their
  // centre of mass decouples their rotation (paper section 2).
  std::vector<double> quadrotor_mass;  // kg, one per leg
  double thrust_min = 0.0;             // per quadrotor, N
  double thrust_max = 0.0;             // per quadrotor, N
  // The motors' static curve, PX4's THR_MDL_FAC: thrust = thrust_max ((1 - k) u + k u^2)
  // for the normalized command u; the simulated autopilots, the agents and the
  // centralized controller all take it from here.
  double thrust_model_factor = 0.0;

  double leg_angle_min = 0.0;              // rad; kept for marker visibility (35 deg on the prototype)
  double leg_angle_max = 0.0;              // rad (65 deg on the prototype)
  std::vector<double> nominal_leg_angles;  // rad, one per leg (50 deg on the prototype)

  // The FKM (eq. 6) reports "singular" when the Jacobian's smallest singular
  // value falls below this (m; J's columns mix units, see docs/model.md).
  double singularity_margin = 0.0;

  MarkerDescription marker;

  int num_legs() const { return static_cast<int>(joints.size()); }
  double TotalMass() const;
};

// Parse and validate. Throws ConfigError naming the file, key and allowed range.
RobotDescription ParseRobotDescription(const ConfigNode& root);
RobotDescription LoadRobotDescription(const std::string& path);
RobotDescription RobotDescriptionFromYaml(const std::string& text, const std::string& source_name);

// The leg direction at theta = 0, x0_i = normalize(axis x z_P): horizontal and
// perpendicular to the axis. With the standard axis z_P x r_i it equals r_i, the
// outward unit vector from P to A_i, so theta_i is the angle below the platform
// plane and l_i = cos(theta_i) r_i - sin(theta_i) z_P (docs/frames.md).
Eigen::Vector3d LegZeroDirection(const JointDescription& joint);

}  // namespace fpr::model
