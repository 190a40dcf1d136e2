// Seeded random robots and states for property tests (manif / Pinocchio style):
// geometry, masses and inertias vary so that no test passes by symmetry.
#pragma once

#include <Eigen/Core>
#include <random>
#include <string>

#include "fpr/model/robot_description.h"
#include "fpr/model/robot_model.h"

namespace fpr::test {

// n legs with joints scattered around a circle (random radius, height and
// spacing), revolute axes tilted up to 30 degrees from the tangent, random leg
// length / centre of mass, full (non-diagonal) physically valid inertias, and
// different quadrotor masses.
model::RobotDescription RandomRobot(int n, std::mt19937& rng);

// Platform anywhere within 2 m, any orientation, leg angles in [0.3, 1.3] rad.
Eigen::VectorXd RandomConfiguration(const model::RobotModel& model, std::mt19937& rng);

// Each component in [-scale, scale].
Eigen::VectorXd RandomVelocity(const model::RobotModel& model, std::mt19937& rng, double scale = 1.0);

// A random valid inertia with principal moments in [lo, hi] and random principal axes.
Eigen::Matrix3d RandomInertia(std::mt19937& rng, double lo, double hi);

// Path of a file in the source tree (data/robots/..., tests/...).
std::string SourcePath(const std::string& relative);

}  // namespace fpr::test
