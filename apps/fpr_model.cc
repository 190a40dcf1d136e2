// fpr-model: validates a robot description and prints what a user checks against
// the real robot (total mass, hover thrusts, singularity margin, leg-angle limits),
// or, with --q/--nu and --json, the model's quantities at one state.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/model/robot_description.h"
#include "fpr/model/robot_model.h"
#include "fpr/model/statics.h"
#include "fpr/vision/marker.h"

namespace {

using fpr::kDeg;
using fpr::model::RobotModel;

// "a,b,c" -> numbers; the message names the option and the bad element.
Eigen::VectorXd ParseList(const std::string& option, const std::string& text, int expected, const std::string& layout) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const std::optional<double> v = fpr::ParseNumber(item);
    if (!v) throw fpr::ConfigError(option + ": '" + item + "' is not a finite number");
    values.push_back(*v);
  }
  if (static_cast<int>(values.size()) != expected) {
    throw fpr::ConfigError(option + ": expected " + std::to_string(expected) + " comma-separated numbers (" + layout +
                           "), got " + std::to_string(values.size()));
  }
  return Eigen::Map<Eigen::VectorXd>(values.data(), expected);
}

nlohmann::json Rows(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json List(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

struct Summary {
  double total_mass = 0.0;
  fpr::model::StaticThrusts hover;
  fpr::model::FkmResult fkm;
  std::vector<bool> nominal_in_limits;
};

Summary Summarize(const RobotModel& model) {
  Summary s;
  const auto& d = model.description();
  s.total_mass = d.TotalMass();
  const Eigen::VectorXd q = model.NominalConfiguration();
  s.hover = fpr::model::ComputeStaticThrusts(model, q);
  fpr::model::ModelWorkspace ws(model);
  model.ComputeKinematics(q, ws);
  Eigen::VectorXd nu(model.nv());
  s.fkm = model.ComputeFkm(Eigen::VectorXd::Zero(3 * model.num_legs()), ws, nu);
  for (double a : d.nominal_leg_angles) s.nominal_in_limits.push_back(a >= d.leg_angle_min && a <= d.leg_angle_max);
  return s;
}

bool PrintSummary(const RobotModel& model, const Summary& s) {
  const auto& d = model.description();
  std::printf("robot %s (%s): %d legs\n", d.name.c_str(), d.source.c_str(), d.num_legs());
  std::printf("  total mass            %.4f kg (platform %.4f, legs %d x %.4f, quadrotors", s.total_mass,
              d.platform_mass, d.num_legs(), d.leg_mass);
  for (double m : d.quadrotor_mass) std::printf(" %.4f", m);
  std::printf(")\n");
  std::printf("  leg-angle limits      [%.1f, %.1f] deg\n", d.leg_angle_min / kDeg, d.leg_angle_max / kDeg);
  std::printf("  nominal configuration platform level at the origin, legs at");
  for (double a : d.nominal_leg_angles) std::printf(" %.1f", a / kDeg);
  std::printf(" deg\n");
  bool all_ok = true;
  for (int i = 0; i < d.num_legs(); ++i) {
    const bool in = s.nominal_in_limits[static_cast<std::size_t>(i)];
    all_ok = all_ok && in;
    std::printf("    leg %d  %.1f deg  %s\n", i + 1, d.nominal_leg_angles[static_cast<std::size_t>(i)] / kDeg,
                in ? "inside the limits" : "OUTSIDE the limits");
  }
  std::printf("  hover thrust at nominal (limits [%.2f, %.2f] N per quadrotor):\n", d.thrust_min, d.thrust_max);
  for (int i = 0; i < d.num_legs(); ++i) {
    const double f = s.hover.magnitude(i);
    const bool in = f >= d.thrust_min && f <= d.thrust_max;
    all_ok = all_ok && in;
    std::printf("    quadrotor %d  %.3f N  tilted %.2f deg from vertical  %s\n", i + 1, f, s.hover.tilt(i) / kDeg,
                in ? "inside the limits" : "OUTSIDE the limits");
  }
  std::printf("  singularity margin at nominal: smallest singular value of J = %.5f (threshold %.5f): %s\n",
              s.fkm.sigma_min, d.singularity_margin, s.fkm.ok() ? "ok" : "SINGULAR");
  all_ok = all_ok && s.fkm.ok();
  std::printf("%s\n", all_ok ? "robot description is valid; nominal configuration is feasible"
                             : "robot description is valid, but the nominal configuration is NOT feasible (see above)");
  return all_ok;
}

nlohmann::json StateJson(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::VectorXd& nu,
                         const Summary& s) {
  const auto& d = model.description();
  fpr::model::ModelWorkspace ws(model);
  model.ComputeKinematics(q, ws);
  model.ComputeDynamics(q, nu, ws);
  Eigen::VectorXd nu_fkm(model.nv());
  const Eigen::VectorXd v_WB = ws.J * nu;
  const fpr::model::FkmResult fkm = model.ComputeFkm(v_WB, ws, nu_fkm);

  nlohmann::json j;
  j["name"] = d.name;
  j["n"] = d.num_legs();
  nlohmann::json joints = nlohmann::json::array();
  for (const auto& jd : d.joints) joints.push_back({{"p_PA", List(jd.p_PA)}, {"axis_P", List(jd.axis_P)}});
  j["joints"] = joints;
  j["leg_length"] = d.leg_length;
  j["leg_com_distance"] = d.leg_com_distance;
  j["mass_platform"] = d.platform_mass;
  j["inertia_platform"] = Rows(d.platform_inertia_P);
  j["mass_leg"] = d.leg_mass;
  j["inertia_leg"] = Rows(d.leg_inertia_L);
  j["mass_quadrotor"] = d.quadrotor_mass;
  j["total_mass"] = s.total_mass;
  j["leg_angle_limits_rad"] = {d.leg_angle_min, d.leg_angle_max};
  j["hover_thrust_n"] = List(s.hover.magnitude);
  j["nominal_sigma_min"] = s.fkm.sigma_min;
  j["singularity_margin"] = d.singularity_margin;
  j["q"] = List(q);
  j["nu"] = List(nu);
  nlohmann::json p_WB = nlohmann::json::array();
  for (int i = 0; i < model.num_legs(); ++i) p_WB.push_back(List(ws.p_WB.segment<3>(3 * i)));
  j["p_WB"] = p_WB;
  j["J"] = Rows(ws.J);
  j["sigma_min"] = fkm.sigma_min;
  j["singular"] = !fkm.ok();
  j["M"] = Rows(ws.M);
  j["c"] = List(ws.C * nu);
  j["g"] = List(ws.g);
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Validate a flying-parallel-robot description and evaluate its model.\n"
      "Without --json: prints total mass, hover thrusts, singularity margin and leg-angle limits at the\n"
      "nominal configuration. With --json: prints one JSON object with the model at --q / --nu\n"
      "(nominal configuration and zero velocity when not given).",
      "fpr-model"};
  std::string robot_file;
  std::string q_text;
  std::string nu_text;
  bool json = false;
  app.add_option("--robot", robot_file, "robot description YAML (e.g. data/robots/ls2n-fpr.yaml)")->required();
  app.add_option("--q", q_text,
                 "configuration px,py,pz,qw,qx,qy,qz,theta_1..theta_n (m, quaternion normalized on input, rad)");
  app.add_option("--nu", nu_text, "velocity vx,vy,vz,wx,wy,wz,thetadot_1..n (v in W, w in P; m/s, rad/s)");
  app.add_flag("--json", json, "print one JSON object instead of the text summary");
  FPR_PARSE(app, argc, argv);

  try {
    const RobotModel model(fpr::model::LoadRobotDescription(robot_file));
    // The marker the robot file names must exist (a typo in the family
    // flies no camera): its family known, its id in it.
    const fpr::model::RobotDescription& d = model.description();
    if (!d.marker.family.empty()) {
      const int ids = fpr::vision::FamilySize(d.marker.family);
      if (d.marker.id >= ids) {
        throw fpr::ConfigError(robot_file + ": marker.id " + std::to_string(d.marker.id) + " is not in " +
                               d.marker.family + " (ids 0 to " + std::to_string(ids - 1) + ")");
      }
    }
    const int n = model.num_legs();
    Eigen::VectorXd q = model.NominalConfiguration();
    Eigen::VectorXd nu = Eigen::VectorXd::Zero(model.nv());
    if (!q_text.empty()) {
      q = ParseList("--q", q_text, model.nq(), "px,py,pz,qw,qx,qy,qz and " + std::to_string(n) + " leg angles");
      if (!(q.segment<4>(3).norm() > 1e-9)) throw fpr::ConfigError("--q: the quaternion qw,qx,qy,qz must not be zero");
      q.segment<4>(3).normalize();
    }
    if (!nu_text.empty()) {
      nu = ParseList("--nu", nu_text, model.nv(), "vx,vy,vz,wx,wy,wz and " + std::to_string(n) + " leg rates");
    }
    const Summary s = Summarize(model);
    if (json) {
      std::cout << StateJson(model, q, nu, s).dump(2) << "\n";
    } else {
      if (!q_text.empty() || !nu_text.empty()) {
        throw fpr::ConfigError("--q and --nu are evaluated in --json mode; add --json");
      }
      // A checker that finds a problem says so in its exit code too.
      if (!PrintSummary(model, s)) return fpr::kExitPartial;
    }
  } catch (const std::exception& e) {
    return fpr::apps::Fail("fpr-model", e);
  }
  return 0;
}
