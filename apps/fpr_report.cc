// fpr-report: tables and plots of fpr-sim runs. For one run (a folder with
// metrics.json) it writes report.md with tables shaped like the paper's
// Table 2 (relative-pose RMSE per drone, raw vision and filtered), Table 3
// (attitude tracking RMSE per drone) and Table 4 (platform roll/pitch and leg
// angles), and PNG plots as Figs. 6-11 (scripts/fpr_plot_run.py, run with
// /usr/bin/python3 and Debian's matplotlib). For a folder of runs (each in
// its own sub-folder) it reports each and writes summary.md: one row per run.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/io/metrics_json.h"
#include "fpr/io/output.h"
#include "fpr/io/process.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// A number from a json object, or "-" when absent or null (how nlohmann
// writes a NaN). ReadMetrics has checked the kinds of the keys it knows.
std::string Num(const json& j, const char* key, int digits, double scale = 1.0) {
  if (!j.is_object() || !j.contains(key) || j[key].is_null()) return "-";
  return Fixed(j[key].get<double>() * scale, digits);
}

// The run's per-drone objects (none when absent).
const json& Drones(const json& m) {
  static const json none = json::array();
  return m.contains("drones") ? m["drones"] : none;
}

// metrics.json, parsed and its keys' kinds checked (a wrong kind is named
// with its key, not left to a get() whose type error names none).
json ReadMetrics(const fs::path& dir) {
  const std::string path = (dir / "metrics.json").string();
  std::ifstream in(path);
  if (!in) throw fpr::ConfigError(path + ": cannot read");
  json m;
  try {
    m = json::parse(in);
  } catch (const json::exception& e) {
    throw fpr::ConfigError(path + ": not JSON (" + e.what() + ")");
  }
  fpr::io::CheckMetricsJson(m, path);
  return m;
}

std::string Tables(const json& m) {
  std::ostringstream o;
  o << "# " << m.value("scenario", "run") << " (" << m.value("controller", "?") << ", " << m.value("estimation", "?")
    << ", seed " << m.value("seed", 0) << ")\n\n";
  o << "Duration " << Num(m, "duration_s", 1) << " s, metrics from " << Num(m, "metrics_from_s", 1)
    << " s; crashed: " << (m.value("crashed", false) ? "yes" : "no") << "; real-time factor "
    << Num(m, "realtime_factor", 1) << ".\n\n";
  const json& drones = Drones(m);
  if (!drones.empty() && drones[0].contains("relative_pose_filtered")) {
    o << "## Relative pose X_PB, RMSE per drone (cf. Table 2)\n\n"
      << "| drone | | x (cm) | y (cm) | z (cm) | roll (deg) | pitch (deg) | yaw (deg) | detection |\n"
      << "|---|---|---|---|---|---|---|---|---|\n";
    for (const json& d : drones) {
      for (const char* kind : {"relative_pose_raw", "relative_pose_filtered"}) {
        if (!d.contains(kind)) continue;
        const json& r = d[kind];
        o << "| " << d.value("drone", -1) << " | "
          << (std::string(kind).find("raw") != std::string::npos ? "raw" : "filtered") << " | "
          << Num(r, "x_rmse_m", 2, 100) << " | " << Num(r, "y_rmse_m", 2, 100) << " | " << Num(r, "z_rmse_m", 2, 100)
          << " | " << Num(r, "roll_rmse_deg", 2) << " | " << Num(r, "pitch_rmse_deg", 2) << " | "
          << Num(r, "yaw_rmse_deg", 2) << " | "
          << (d.contains("detection_rate") ? Fixed(100 * d["detection_rate"].get<double>(), 1) + " %" : "-") << " |\n";
      }
    }
    o << "\n";
  }
  if (!drones.empty()) {
    o << "## Attitude tracking RMSE per drone, setpoint against the autopilot's attitude estimate in O_i (cf. Table "
         "3)\n\n"
      << "| drone | roll (deg) | pitch (deg) | yaw (deg) |\n|---|---|---|---|\n";
    for (const json& d : drones) {
      const json a = d.value("attitude_tracking", json::object());
      o << "| " << d.value("drone", -1) << " | " << Num(a, "roll_rmse_deg", 2) << " | " << Num(a, "pitch_rmse_deg", 2)
        << " | " << Num(a, "yaw_rmse_deg", 2) << " |\n";
    }
    o << "\n";
  }
  o << "## Robot tracking RMSE (cf. Table 4)\n\n"
    << "| platform roll (deg) | platform pitch (deg) | leg angles (deg) | position (m) |\n|---|---|---|---|\n"
    << "| " << Num(m, "roll_rmse_deg", 2) << " | " << Num(m, "pitch_rmse_deg", 2) << " | "
    << Num(m, "leg_angle_rmse_deg", 2) << " | " << Num(m, "pos_err_rmse_m", 3) << " |\n\n";
  std::vector<std::string> task;
  if (m.contains("success")) task.push_back(std::string("success: ") + (m["success"].get<bool>() ? "yes" : "no"));
  if (m.contains("final_error_m")) task.push_back("final error to the target " + Num(m, "final_error_m", 3) + " m");
  if (m.contains("force_est_err_n")) task.push_back("load estimate error " + Num(m, "force_est_err_n", 2) + " N");
  if (m.contains("force_rmse_n")) task.push_back("contact force RMSE " + Num(m, "force_rmse_n", 2) + " N");
  if (m.contains("target_xy_error_rmse_m")) {
    task.push_back("positioning error in contact " + Num(m, "target_xy_error_rmse_m", 3) + " m");
  }
  if (!task.empty()) {
    o << "## Task\n\n";
    for (const std::string& t : task) o << "- " << t << "\n";
    o << "\n";
  }
  return o.str();
}

// The plotting script: installed next to the data, or in the source tree.
fs::path PlotScript(const char* argv0) {
  const fs::path exe_dir = fs::absolute(argv0).parent_path();
  for (const fs::path& p :
       {exe_dir / "../share/fpr/scripts/fpr_plot_run.py", fs::path(FPR_SOURCE_DIR) / "scripts/fpr_plot_run.py"}) {
    if (fs::exists(p)) return p.lexically_normal();
  }
  throw fpr::ConfigError("the plotting script fpr_plot_run.py is not installed (use --no-plots for the tables only)");
}

void Plot(const fs::path& script, const fs::path& run, const fs::path& out) {
  const std::string python = "/usr/bin/python3";
  if (!fs::exists(python)) {
    throw fpr::ConfigError(
        "plots need /usr/bin/python3 with matplotlib (scripts/setup installs python3-matplotlib); "
        "--no-plots writes the tables only");
  }
  // An argument vector, no shell: a folder's name is never a command.
  const std::string log = (out / "plots.txt").string();
  const fpr::io::ExitStatus s =
      fpr::io::RunProcess({python, script.string(), run.string(), out.string()}, {log, log}, 600.0);
  if (!s.Ok()) {
    std::ifstream in(log);
    std::string last, line;
    while (std::getline(in, line)) last = line;
    throw fpr::ConfigError(run.string() + ": plotting failed (" + s.Describe() + "): " + last + " (all of it in " +
                           log + ")");
  }
}

// One run's report.md (and plots); returns its summary row. json's own
// exceptions (a value of the wrong type) become errors naming the file.
std::string ReportRun(const fs::path& run, const fs::path& script, bool no_plots) {
  const json m = ReadMetrics(run);
  std::ostringstream row;
  try {
    if (!m.is_object()) throw fpr::ConfigError("not a JSON object");
    // fpr-sim and fpr-sitl write both; a report of neither is a report of nothing.
    for (const char* key : {"scenario", "duration_s"}) {
      if (!m.contains(key))
        throw fpr::ConfigError(std::string("no key '") + key + "': not a run of fpr-sim or fpr-sitl");
    }
    fpr::io::WriteFileAtomically((run / "report.md").string(), Tables(m));
    double detection = 2, pos = -1, rot = -1;
    for (const json& d : Drones(m)) {
      if (d.contains("detection_rate")) detection = std::min(detection, d["detection_rate"].get<double>());
      if (!d.contains("relative_pose_filtered")) continue;
      const json& f = d["relative_pose_filtered"];
      for (const char* k : {"x_rmse_m", "y_rmse_m", "z_rmse_m"}) pos = std::max(pos, 100 * f.value(k, 0.0));
      for (const char* k : {"roll_rmse_deg", "pitch_rmse_deg", "yaw_rmse_deg"}) rot = std::max(rot, f.value(k, 0.0));
    }
    row << "| " << run.filename().string() << " | " << m.value("scenario", "?") << " | " << m.value("controller", "?")
        << " | " << m.value("estimation", "?") << " | " << m.value("seed", 0) << " | "
        << (m.value("crashed", false) ? "yes" : "no") << " | " << Num(m, "roll_rmse_deg", 2) << " | "
        << Num(m, "pitch_rmse_deg", 2) << " | " << Num(m, "leg_angle_rmse_deg", 2) << " | "
        << (detection <= 1 ? Fixed(100 * detection, 1) + " %" : "-") << " | " << (pos >= 0 ? Fixed(pos, 2) : "-")
        << " | " << (rot >= 0 ? Fixed(rot, 2) : "-") << " | "
        << (m.contains("success") ? (m["success"].get<bool>() ? "yes" : "no") : "-") << " | "
        << Num(m, "final_error_m", 3) << " | " << Num(m, "force_est_err_n", 2) << " | " << Num(m, "force_rmse_n", 2)
        << " | " << Num(m, "target_xy_error_rmse_m", 3) << " | " << Num(m, "max_tilt_deg", 1) << " | "
        << Num(m, "realtime_factor", 1) << " |\n";
  } catch (const json::exception& e) {
    throw fpr::ConfigError((run / "metrics.json").string() + ": a value of the wrong kind (" + e.what() + ")");
  } catch (const fpr::ConfigError& e) {
    const std::string what = e.what();
    if (what.find(run.string()) != std::string::npos) throw;
    throw fpr::ConfigError((run / "metrics.json").string() + ": " + what);
  }
  if (!no_plots) Plot(script, run, run);
  return row.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Tables (report.md, shaped like the paper's Tables 2-4) and plots (Figs. 6-11) of fpr-sim runs.",
               "fpr-report"};
  std::string dir_arg;
  bool no_plots = false;
  app.add_option("DIR", dir_arg, "an fpr-sim --out folder, or a folder of them (then also summary.md)")->required();
  app.add_flag("--no-plots", no_plots, "tables only");
  FPR_PARSE(app, argc, argv);
  try {
    const fs::path dir(dir_arg);
    if (!fs::is_directory(dir)) throw fpr::ConfigError(dir_arg + ": no such folder");
    std::vector<fs::path> runs;
    if (fs::exists(dir / "metrics.json")) {
      runs.push_back(dir);
    } else {
      for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
        if (e.is_directory() && fs::exists(e.path() / "metrics.json")) runs.push_back(e.path());
      }
      std::sort(runs.begin(), runs.end());
    }
    if (runs.empty()) throw fpr::ConfigError(dir_arg + ": no metrics.json in it or in its sub-folders (fpr-sim --out)");
    const fs::path script = no_plots ? fs::path() : PlotScript(argv[0]);
    std::string rows;
    std::vector<std::pair<fs::path, std::string>> bad;  // runs not reported, and why
    for (const fs::path& run : runs) {
      // One bad run is listed with its reason; the others are still reported.
      try {
        rows += ReportRun(run, script, no_plots);
        std::printf("%s: report.md%s\n", run.string().c_str(), no_plots ? "" : " and plots");
      } catch (const std::exception& e) {
        std::fprintf(stderr, "fpr-report: %s\n", e.what());
        bad.emplace_back(run, e.what());
      }
    }
    if (runs.size() > 1 || runs.front() != dir) {
      std::ostringstream summary;
      summary
          << "# Summary of " << runs.size() - bad.size() << " runs\n\n"
          << "| run | scenario | controller | estimation | seed | crashed | roll (deg) | pitch (deg) | legs (deg) | "
             "detection (min) | filter pos. (cm, max) | filter rot. (deg, max) | success | final error (m) | load "
             "error (N) | force RMSE (N) | xy error (m) | max tilt (deg) | real time |\n"
          << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
          << rows;
      if (!bad.empty()) {
        summary << "\n## Not reported\n\n";
        for (const auto& [run, why] : bad) summary << "- " << run.filename().string() << ": " << why << "\n";
      }
      fpr::io::WriteFileAtomically((dir / "summary.md").string(), summary.str());
      std::printf("%s\n", (dir / "summary.md").string().c_str());
    }
    if (!bad.empty()) {
      std::fprintf(stderr, "fpr-report: %zu of %zu runs not reported\n", bad.size(), runs.size());
      return bad.size() == runs.size() ? fpr::kExitBadInput : fpr::kExitPartial;
    }
  } catch (const std::exception& e) {
    return fpr::apps::Fail("fpr-report", e);
  }
  return 0;
}
