// fpr-study: studies of many fpr-sim runs. `plan` writes one run per line
// (scenario x seed x imperfection set for the error budget, or a scenario
// key swept over values for where the method breaks); an engine runs the
// lines: `run` (a local process pool), GNU parallel or a Slurm array over
// `exec` (the scripts `scripts` writes); `merge` reads the runs' metrics into
// results.csv and tables.md, the budget shaped as the paper's Tables 2-4.
//
// Why our own and not a workflow tool: a plan is a text file and `exec` runs
// one line of it, so any engine that can run a command per line runs a
// study; what the engines lack is the budget's arithmetic and the resume
// rule (a run is done when its metrics.json exists: fpr-sim writes it last,
// atomically; a run killed half way is run again, nothing else is lost).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "data_path.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/io/metrics_json.h"
#include "fpr/io/output.h"
#include "fpr/io/process.h"
#include "fpr/sim/realism.h"

namespace fs = std::filesystem;
using namespace fpr;
using nlohmann::json;

namespace {

constexpr const char* kPlanHeader = "# fpr-study/1";
constexpr const char* kColumns = "id\tscenario\tseed\tpipeline\tset\tvalue\targuments...";

// One line of a plan: what it is (for the merge) and fpr-sim's arguments.
struct PlanRow {
  std::string id, scenario, pipeline = "ours", set, value = "-";
  unsigned seed = 1;
  std::vector<std::string> args;
};

std::string Join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? sep : "") + v[k];
  return s;
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  if (!s.empty() && s.back() == sep) out.emplace_back();
  return out;
}

// "1-3,7" -> 1 2 3 7.
std::vector<unsigned> Seeds(const std::string& text) {
  std::vector<unsigned> out;
  if (text.find_first_not_of(" \t,") == std::string::npos) throw ConfigError("--seeds '" + text + "': no seed");
  for (const std::string& part : Split(text, ',')) {
    const std::size_t dash = part.find('-');
    try {
      if (dash == std::string::npos) {
        out.push_back(static_cast<unsigned>(std::stoul(part)));
      } else {
        const unsigned a = static_cast<unsigned>(std::stoul(part.substr(0, dash)));
        const unsigned b = static_cast<unsigned>(std::stoul(part.substr(dash + 1)));
        if (b < a || b - a > 100000) throw std::invalid_argument("range");
        for (unsigned s = a; s <= b; ++s) out.push_back(s);
      }
    } catch (const std::exception&) {
      throw ConfigError("--seeds " + text + ": expected numbers and ranges such as 1-5,9");
    }
  }
  return out;
}

void WritePlan(const std::string& dir, const std::vector<PlanRow>& rows, const json& study) {
  std::ostringstream t;
  t << kPlanHeader << " plan: one fpr-sim run per line, tab-separated: " << kColumns << "\n";
  for (const PlanRow& r : rows) {
    for (const std::string& a : r.args) {
      if (a.find('\t') != std::string::npos || a.find('\n') != std::string::npos) {
        throw ConfigError("an argument with a tab or a newline cannot go in a plan: " + a);
      }
    }
    t << r.id << '\t' << r.scenario << '\t' << r.seed << '\t' << r.pipeline << '\t' << r.set << '\t' << r.value << '\t'
      << Join(r.args, "\t") << "\n";
  }
  fs::create_directories(dir);
  io::WriteFileAtomically(dir + "/plan.tsv", t.str());
  io::WriteFileAtomically(dir + "/study.json", study.dump(2) + "\n");
}

std::vector<PlanRow> ReadPlan(const std::string& dir) {
  const std::string path = dir + "/plan.tsv";
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open (write a plan with fpr-study plan)");
  std::string line;
  std::getline(in, line);
  if (line.rfind(kPlanHeader, 0) != 0) throw ConfigError(path + ":1: not an fpr-study/1 plan");
  std::vector<PlanRow> rows;
  std::set<std::string> ids;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = Split(line, '\t');
    if (f.size() < 7) throw ConfigError(path + ":" + std::to_string(n) + ": expected " + kColumns);
    PlanRow r;
    r.id = f[0];
    // An id names the run's folder (runs/ID): a path in it would write
    // anywhere (../../esc).
    const bool safe_id = !r.id.empty() && r.id.size() <= 64 && r.id[0] != '.' && r.id[0] != '-' &&
                         r.id.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-") ==
                             std::string::npos;
    if (!safe_id) {
      throw ConfigError(path + ":" + std::to_string(n) + ": id '" + r.id +
                        "' is not a run id (1 to 64 of letters, digits, '_', '.', '-', not starting with '.' or '-')");
    }
    r.scenario = f[1];
    try {
      r.seed = static_cast<unsigned>(std::stoul(f[2]));
    } catch (const std::exception&) {
      throw ConfigError(path + ":" + std::to_string(n) + ": seed '" + f[2] + "' is not a number");
    }
    r.pipeline = f[3];
    r.set = f[4];
    r.value = f[5];
    r.args.assign(f.begin() + 6, f.end());
    if (!ids.insert(r.id).second) throw ConfigError(path + ":" + std::to_string(n) + ": id " + r.id + " twice");
    rows.push_back(std::move(r));
  }
  return rows;
}

// ---- plan

struct PlanArgs {
  std::string out, design = "budget", realism = "paper-prototype", seeds = "1-3", sweep, values, estimation = "vision";
  std::vector<std::string> scenarios, pipelines = {"ours", "paper"};
  double duration = 0;
  bool force = false;
};

// The named sweeps of docs/limits.md: which key, on which scenario.
struct SweepSpec {
  std::string name, scenario, key, values, what;
  double lo = -1e9, hi = 1e9;  // the values a run can mean
};
const std::vector<SweepSpec>& Sweeps() {
  static const std::vector<SweepSpec> s = {
      {"legs", "hover", "teleop", "35,40,45,50,55,60,63,66,70", "leg angle (deg): the marker leaves the view", 10, 80},
      {"marker_size", "hover", "estimation.marker_size", "0.05,0.07,0.09,0.109,0.13,0.16", "marker size (m)", 0.005, 2},
      {"camera_rate", "teleop", "estimation.camera_rate_hz", "5,8,10,15,20,30", "camera rate (Hz)", 0.5, 1000},
      {"latency", "teleop", "estimation.latency_s", "0.02,0.05,0.1,0.15,0.2,0.25", "camera latency (s)", 0, 5},
      {"zeta_loss", "teleop", "faults.network.loss", "0,0.1,0.2,0.4,0.6,0.8,0.9", "zeta loss (fraction)", 0, 1},
      {"zeta_delay", "teleop", "faults.network.latency_s", "0,0.02,0.05,0.1,0.2,0.3", "zeta delay (s)", 0, 10},
      {"calibration", "hover", "realism.calibration.scale", "1,2,5,10,20,40",
       "calibration error (x the wizard's sigma)", 0, 1000},
      {"payload", "experiment1", "load.mass", "0.2,0.4,0.6,0.8,1.0,1.2,1.6",
       "payload mass (kg), experiment 1's pick-up", 0, 50},
      {"wind", "hover", "wind.mean_force", "0,1,2,3,4,6,8", "wind force along x (N)", -100, 100},
      {"contact_force", "contact", "teleop", "2,5,10,15,20,30", "desired contact force (N)", 0, 200},
  };
  return s;
}

// fpr-sim's --set arguments for one swept value.
std::vector<std::string> SweepSet(const SweepSpec& s, const std::string& v, double duration) {
  const std::string d = std::to_string(duration);
  if (s.name == "legs")
    return {"--set", "teleop=[{from_s: 0, to_s: " + d + ", legs_deg: [" + v + ", " + v + ", " + v + "]}]"};
  if (s.name == "wind") return {"--set", s.key + "=[" + v + ", 0, 0]"};
  if (s.name == "contact_force") {
    // The contact scenario's approach, then this force, and the metrics against it.
    return {"--set",
            "teleop=[{from_s: 1, to_s: 3, v_H: [0, 0, 0.1]}, {from_s: 3, to_s: " + d + ", force_d: [0, 0, " + v + "]}]",
            "--set", "contact_metrics={force_n: " + v + ", from_s: 8, to_s: " + d + "}"};
  }
  return {"--set", s.key + "=" + v};
}

int Plan(const PlanArgs& a, const char* argv0) {
  if (fs::exists(a.out + "/plan.tsv") && !a.force) {
    throw ConfigError(a.out +
                      " already has a plan (--force writes a new one; its finished runs are kept if their ids "
                      "are the same)");
  }
  std::vector<PlanRow> rows;
  json study = {{"format", "fpr-study/1"}, {"design", a.design}, {"seeds", a.seeds}, {"estimation", a.estimation}};
  const std::vector<unsigned> seeds = Seeds(a.seeds);
  const auto base = [&](const std::string& scenario, unsigned seed, const std::string& pipeline) {
    std::vector<std::string> args = {"--scenario",   scenario,     "--seed",       std::to_string(seed),
                                     "--estimation", a.estimation, "--controller", "decentralized"};
    if (a.duration > 0) args.insert(args.end(), {"--duration", std::to_string(a.duration)});
    if (pipeline != "ours") args.insert(args.end(), {"--pipeline", pipeline});
    return args;
  };
  const auto add = [&](const std::string& prefix, const std::string& scenario, unsigned seed,
                       const std::string& pipeline, const std::string& set, const std::string& value,
                       std::vector<std::string> args) {
    char id[64];
    std::snprintf(id, sizeof id, "%s%05zu", prefix.c_str(), rows.size() + 1);
    rows.push_back({id, scenario, pipeline, set, value, seed, std::move(args)});
  };
  if (a.design == "budget") {
    const std::string realism = apps::ResolveData(a.realism, "realism", "realism set", argv0);
    const sim::RealismConfig r = sim::LoadRealism(realism);  // checked here, not in every run
    const std::vector<std::string> scenarios =
        a.scenarios.empty() ? std::vector<std::string>{"experiment1", "experiment2"} : a.scenarios;
    study["realism"] = realism;
    study["scenarios"] = scenarios;
    study["pipelines"] = a.pipelines;
    study["imperfections"] = r.Active();
    for (const std::string& scenario : scenarios) {
      for (const std::string& pipeline : a.pipelines) {
        if (pipeline != "ours" && pipeline != "paper") throw ConfigError("--pipelines: ours or paper, not " + pipeline);
        for (unsigned seed : seeds) {
          std::vector<std::string> ideal = base(scenario, seed, pipeline);
          ideal.insert(ideal.end(), {"--realism", "off"});
          add("b", scenario, seed, pipeline, "ideal", "-", ideal);
          std::vector<std::string> all = base(scenario, seed, pipeline);
          all.insert(all.end(), {"--realism", realism});
          add("b", scenario, seed, pipeline, "all", "-", all);
          // One factor at a time, and all but one, for our pipeline; the
          // paper's is compared on the two ends (ideal, all).
          if (pipeline != "ours") continue;
          for (const std::string& key : r.Active()) {
            std::vector<std::string> only = all;
            only.insert(only.end(), {"--realism-only", key});
            add("b", scenario, seed, pipeline, "only:" + key, "-", only);
            std::vector<std::string> but = all;
            but.insert(but.end(), {"--realism-off", key});
            add("b", scenario, seed, pipeline, "all-but:" + key, "-", but);
          }
        }
      }
    }
  } else if (a.design == "sweep") {
    const auto spec =
        std::find_if(Sweeps().begin(), Sweeps().end(), [&](const SweepSpec& s) { return s.name == a.sweep; });
    if (spec == Sweeps().end()) {
      std::string names;
      for (const SweepSpec& s : Sweeps()) names += (names.empty() ? "" : ", ") + s.name;
      throw ConfigError("--sweep " + a.sweep + ": not a sweep (" + names + ")");
    }
    const std::string scenario = a.scenarios.empty() ? spec->scenario : a.scenarios.front();
    const std::string values = a.values.empty() ? spec->values : a.values;
    // Checked here, not found out in every run: finite numbers in the range
    // the swept key means.
    for (const std::string& v : Split(values, ',')) {
      const std::optional<double> x = ParseNumber(v);
      if (!x || *x < spec->lo || *x > spec->hi) {
        char text[200];
        std::snprintf(text, sizeof text, "--values: '%s' is not a number in [%g, %g] (%s)", v.c_str(), spec->lo,
                      spec->hi, spec->what.c_str());
        throw ConfigError(text);
      }
    }
    // 20 s, but experiment 1's pick-up (its operator flies to the load) needs its own 45.
    const double duration = a.duration > 0 ? a.duration : spec->scenario == "experiment1" ? 45 : 20;
    study["sweep"] = spec->name;
    study["key"] = spec->key;
    study["what"] = spec->what;
    study["scenario"] = scenario;
    std::string realism;
    if (a.realism != "off") {
      realism = fs::absolute(apps::ResolveData(a.realism, "realism", "realism set", argv0)).string();
      sim::LoadRealism(realism);  // a robot file or a typo is refused now, not in each run
    }
    study["realism"] = a.realism == "off" ? "off" : realism;
    for (const std::string& v : Split(values, ',')) {
      for (unsigned seed : seeds) {
        std::vector<std::string> args = base(scenario, seed, "ours");
        if (a.duration <= 0) args.insert(args.end(), {"--duration", std::to_string(duration)});
        if (spec->name == "legs") args.insert(args.end(), {"--set", "beyond_leg_limits=true"});
        if (spec->name == "calibration") {
          // The preset's calibration alone, its sigma scaled.
          if (realism.empty()) throw ConfigError("--sweep calibration needs a --realism set with a calibration");
          args.insert(args.end(), {"--set", "realism.preset=" + realism, "--realism-only", "calibration"});
        } else if (!realism.empty()) {
          args.insert(args.end(), {"--set", "realism.preset=" + realism});
        }
        const std::vector<std::string> set = SweepSet(*spec, v, duration);
        args.insert(args.end(), set.begin(), set.end());
        add("s", scenario, seed, "ours", "sweep:" + spec->name, v, args);
      }
    }
  } else {
    throw ConfigError("--design: budget or sweep, not " + a.design);
  }
  WritePlan(a.out, rows, study);
  std::printf("wrote %s/plan.tsv: %zu runs (fpr-study run %s, or fpr-study scripts %s for GNU parallel and Slurm)\n",
              a.out.c_str(), rows.size(), a.out.c_str(), a.out.c_str());
  return 0;
}

// ---- run and exec

std::string RunDir(const std::string& dir, const PlanRow& r) { return dir + "/runs/" + r.id; }
// What a run ran: its fpr-sim arguments, one per line, kept beside its
// metrics (a plan written again with --force keeps its ids; a run of old
// values must not be merged as the new ones).
std::string RanWith(const PlanRow& r) {
  std::string text;
  for (const std::string& a : r.args) text += a + "\n";
  return text;
}
std::string RanWithPath(const std::string& dir, const PlanRow& r) { return RunDir(dir, r) + "/ran-with.txt"; }
// Why a run is not done (empty when it is): no metrics.json, one that is not
// JSON (cut short), or one from other arguments than the plan's row.
std::string NotDone(const std::string& dir, const PlanRow& r) {
  const std::string m = RunDir(dir, r) + "/metrics.json";
  if (!fs::exists(m)) return "missing";
  std::ifstream in(m);
  try {
    json j;
    in >> j;
    if (!j.is_object()) return "corrupt: " + m + " is not a JSON object";
  } catch (const json::exception& e) {
    return "corrupt: " + m + ": " + e.what();
  }
  std::ifstream ran(RanWithPath(dir, r));
  std::ostringstream text;
  text << ran.rdbuf();
  if (!ran || text.str() != RanWith(r)) return "stale: " + RanWithPath(dir, r) + " is not this plan's row";
  return "";
}
bool Done(const std::string& dir, const PlanRow& r) { return NotDone(dir, r).empty(); }
// fpr-sim's output of a run, beside its folder (which fpr-sim --force replaces).
std::string LogPath(const std::string& dir, const PlanRow& r) { return dir + "/runs/" + r.id + ".log"; }

std::string FprSim(const char* argv0) {
  // fpr-sim beside this program (the build's bin/, or an install's).
  const fs::path beside = fs::absolute(argv0).parent_path() / "fpr-sim";
  return fs::exists(beside) ? beside.string() : std::string("fpr-sim");
}

std::vector<std::string> Command(const std::string& dir, const PlanRow& r, const char* argv0) {
  std::vector<std::string> argv = {FprSim(argv0)};
  argv.insert(argv.end(), r.args.begin(), r.args.end());
  argv.insert(argv.end(), {"--out", RunDir(dir, r), "--force", "--quiet"});
  return argv;
}

// A run's end: done, or failed with the reason in failed.txt (which a
// later success removes).
void Record(const std::string& dir, const PlanRow& r, const io::ExitStatus& status) {
  const std::string failed = RunDir(dir, r) + "/failed.txt";
  if (status.Ok() && fs::exists(RunDir(dir, r) + "/metrics.json"))
    io::WriteFileAtomically(RanWithPath(dir, r), RanWith(r));
  if (status.Ok() && Done(dir, r)) {
    fs::remove(failed);
    return;
  }
  std::string tail;
  std::ifstream log(LogPath(dir, r));
  std::ostringstream all;
  all << log.rdbuf();
  tail = all.str();
  if (tail.size() > 2000) tail = tail.substr(tail.size() - 2000);
  fs::create_directories(RunDir(dir, r));
  io::WriteFileAtomically(failed, status.Describe() + "\n" + tail);
}

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

int Run(const std::string& dir, int jobs, double timeout_s, const char* argv0) {
  const std::vector<PlanRow> rows = ReadPlan(dir);
  std::vector<const PlanRow*> todo;
  for (const PlanRow& r : rows) {
    if (!Done(dir, r)) todo.push_back(&r);
  }
  std::printf("%zu runs, %zu done, %zu to run on %d jobs\n", rows.size(), rows.size() - todo.size(), todo.size(), jobs);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  struct Slot {
    const PlanRow* row;
    io::ChildProcess child;
    std::chrono::steady_clock::time_point start;
  };
  std::vector<Slot> running;
  std::size_t next = 0, ok = 0, failed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(dir + "/runs");
  while ((next < todo.size() || !running.empty()) && !g_stop) {
    while (running.size() < static_cast<std::size_t>(jobs) && next < todo.size()) {
      const PlanRow& r = *todo[next++];
      const std::string log = LogPath(dir, r);
      running.push_back(
          {&r, io::ChildProcess::Start(Command(dir, r, argv0), {log, log}), std::chrono::steady_clock::now()});
    }
    for (auto it = running.begin(); it != running.end();) {
      std::optional<io::ExitStatus> status = it->child.Wait(0.0);
      const double age = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->start).count();
      if (!status && timeout_s > 0 && age > timeout_s) {
        it->child.Signal(SIGKILL);
        status = it->child.Wait();
        status->timed_out = true;
      }
      if (!status) {
        ++it;
        continue;
      }
      Record(dir, *it->row, *status);
      (status->Ok() && Done(dir, *it->row) ? ok : failed) += 1;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "[%zu/%zu] %s %s in %.1f s (%.0f runs/h)\n", ok + failed, todo.size(), it->row->id.c_str(),
                   status->Ok() ? "done" : status->Describe().c_str(), age,
                   3600.0 * static_cast<double>(ok + failed) / wall);
      it = running.erase(it);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // Interrupted: the children (process groups) go with their slots.
  running.clear();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%zu done, %zu failed%s in %.0f s: %.1f runs per hour per job\n", ok, failed,
              g_stop ? " (interrupted: run again to go on)" : "", wall,
              3600.0 * static_cast<double>(ok + failed) / std::max(wall, 1e-9) / jobs);
  return failed > 0 || g_stop ? 1 : 0;
}

int Exec(const std::string& dir, int index, const std::string& id, const char* argv0) {
  const std::vector<PlanRow> rows = ReadPlan(dir);
  const PlanRow* row = nullptr;
  if (index > 0) {
    if (index > static_cast<int>(rows.size())) {
      throw ConfigError("--index " + std::to_string(index) + ": the plan has " + std::to_string(rows.size()) + " runs");
    }
    row = &rows[static_cast<std::size_t>(index - 1)];
  } else {
    for (const PlanRow& r : rows) {
      if (r.id == id) row = &r;
    }
    if (!row) throw ConfigError("--id " + id + ": not in " + dir + "/plan.tsv");
  }
  if (Done(dir, *row)) {
    std::printf("%s: done already\n", row->id.c_str());
    return 0;
  }
  fs::create_directories(dir + "/runs");
  const std::string log = LogPath(dir, *row);
  const io::ExitStatus status = io::RunProcess(Command(dir, *row, argv0), {log, log});
  Record(dir, *row, status);
  std::printf("%s: %s\n", row->id.c_str(), status.Ok() ? "done" : status.Describe().c_str());
  return status.Ok() ? 0 : 1;
}

// A word for the shell, whatever it holds: single-quoted, each ' as '\''.
// The study folder and this program's path go into scripts that bash runs;
// unquoted, a folder named x;rm -rf ~ was a command.
std::string ShellWord(const std::string& s) {
  std::string out = "'";
  for (const char ch : s) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

int Scripts(const std::string& dir, int max_parallel, const char* argv0) {
  const std::vector<PlanRow> rows = ReadPlan(dir);
  const std::string self_path = fs::absolute(argv0).lexically_normal().string();
  const std::string abs_path = fs::absolute(dir).lexically_normal().string();
  // #SBATCH lines are read by sbatch, not a shell: no quoting there, so a
  // folder with a newline or a space is refused for Slurm's sake.
  if (abs_path.find_first_of("\n\r") != std::string::npos) {
    throw ConfigError("the study folder's path holds a line break: scripts cannot name it safely");
  }
  const std::string self = ShellWord(self_path), abs = ShellWord(abs_path);
  const std::string n = std::to_string(rows.size());
  // GNU parallel: one job per line index; over ssh hosts with
  // --sshloginfile (the study folder and the build on a shared file system).
  std::ostringstream p;
  p << "#!/bin/bash\n"
    << "# Runs the study's " << n << " runs with GNU parallel (Debian: parallel). Written by fpr-study scripts.\n"
    << "#   bash " << abs << "/parallel.sh                 # this machine, a job per core\n"
    << "#   bash " << abs << "/parallel.sh --sshloginfile hosts.txt   # over ssh hosts (" << abs
    << " and the build on a shared file system)\n"
    << "# Finished runs are skipped; run it again after an interruption.\n"
    << "set -euo pipefail\n"
    << "seq 1 " << n << " | parallel --joblog " << ShellWord(abs_path + "/parallel.log") << " \"$@\" "
    << ShellWord(ShellWord(self_path) + " exec " + ShellWord(abs_path) + " --index") << " {}\n"
    << self << " merge " << abs << "\n";
  io::WriteFileAtomically(dir + "/parallel.sh", p.str());
  // Slurm: a job array, one task per line.
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# The study's " << n << " runs as a Slurm job array. Written by fpr-study scripts.\n"
    << "#   sbatch " << abs << "/slurm.sbatch\n"
    << "# then, when the array has finished: " << self << " merge " << abs << "\n"
    << "#SBATCH --job-name=fpr-study\n"
    << "#SBATCH --array=1-" << n << "%" << max_parallel << "\n"
    << "#SBATCH --cpus-per-task=1\n"
    << "#SBATCH --mem=2G\n"
    << "#SBATCH --time=01:00:00\n"
    << "#SBATCH --output=" << abs_path << "/runs/slurm-%A_%a.out\n"
    << "set -euo pipefail\n"
    << self << " exec " << abs << " --index \"$SLURM_ARRAY_TASK_ID\"\n";
  io::WriteFileAtomically(dir + "/slurm.sbatch", s.str());
  // Slurm opens each task's --output before the script runs: the folder must exist.
  fs::create_directories(dir + "/runs");
  std::printf("wrote %s/parallel.sh and %s/slurm.sbatch (%s runs)\n", dir.c_str(), dir.c_str(), n.c_str());
  return 0;
}

// ---- merge

// The figures a run contributes, by column name (absent: not in this run).
// A value of another kind than the key's is the run's corruption, not a
// figure to skip: Merge checks the kinds first (io::CheckMetricsJson).
std::map<std::string, double> Figures(const json& m) {
  std::map<std::string, double> f;
  const auto num = [&](const char* key, const char* as) {
    // null is how nlohmann writes a NaN: absent, as in fpr-report.
    if (m.contains(key) && !m[key].is_null()) f[as] = m[key].get<double>();
  };
  num("pos_err_rmse_m", "position_m");
  num("roll_rmse_deg", "roll_deg");
  num("pitch_rmse_deg", "pitch_deg");
  num("leg_angle_rmse_deg", "legs_deg");
  num("final_error_m", "final_error_m");
  num("force_rmse_n", "force_rmse_n");
  num("force_est_err_n", "load_estimate_error_n");
  num("max_tilt_deg", "max_tilt_deg");
  f["crashed"] = m.value("crashed", false) ? 1 : 0;
  if (m.contains("success")) f["success"] = m["success"].get<bool>() ? 1 : 0;
  if (!m.contains("drones")) return f;
  // Table 2 and 3 per axis, Table 4's detection: averaged over the drones
  // (the paper's tables list them per drone; the budget needs one figure).
  const char* axes[] = {"x_rmse_m", "y_rmse_m", "z_rmse_m", "roll_rmse_deg", "pitch_rmse_deg", "yaw_rmse_deg"};
  const char* names[] = {"x", "y", "z", "roll", "pitch", "yaw"};
  double detection = 0, detection_min = 1, failsafe = 0, stale = 0;
  int drones = 0;
  std::map<std::string, double> sum;
  for (const json& d : m["drones"]) {
    ++drones;
    for (const char* kind : {"relative_pose_raw", "relative_pose_filtered"}) {
      if (!d.contains(kind)) continue;
      for (int k = 0; k < 6; ++k) {
        const std::string col = std::string(kind == std::string("relative_pose_raw") ? "raw_" : "filtered_") + names[k];
        sum[col] += d[kind].value(axes[k], 0.0);
      }
    }
    if (d.contains("attitude_tracking")) {
      for (const char* a : {"roll_rmse_deg", "pitch_rmse_deg", "yaw_rmse_deg"}) {
        sum[std::string("attitude_") + std::string(a).substr(0, std::string(a).find('_'))] +=
            d["attitude_tracking"].value(a, 0.0);
      }
    }
    if (d.contains("detection_rate")) {
      detection += d["detection_rate"].get<double>();
      detection_min = std::min(detection_min, d["detection_rate"].get<double>());
    }
    failsafe += d.value("failsafe_steps", 0.0);
    stale += d.value("stale_peer_steps", 0.0);
  }
  for (const auto& [k, v] : sum) f[k] = v / drones;
  if (m["drones"].size() > 0 && m["drones"][0].contains("detection_rate")) {
    f["detection"] = detection / drones;
    f["detection_min"] = detection_min;
  }
  f["failsafe_steps"] = failsafe;
  f["stale_peer_steps"] = stale;
  // The steps the agents flew without a peer's fresh zeta, as a fraction
  // of all the drones' steps (each step of each drone counts once).
  if (m.contains("duration_s") && m.contains("metrics_from_s") && drones > 0) {
    const double steps = 50.0 * (m["duration_s"].get<double>()) * drones;
    if (steps > 0) f["stale_fraction"] = stale / steps;
  }
  return f;
}

std::string Num(double v, int digits = 4) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

struct Group {
  std::vector<std::map<std::string, double>> runs;
  std::vector<unsigned> seeds;  // runs[k]'s
  // The mean over the seeds both groups have of this one's figure minus
  // the other's: paired, so that a seed missing on one side (a failed or
  // unfinished run) does not turn seed-to-seed spread into an effect.
  double PairedDifference(const Group& other, const std::string& col, int* n = nullptr) const {
    double s = 0;
    int k = 0;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      for (std::size_t j = 0; j < other.runs.size(); ++j) {
        if (other.seeds[j] != seeds[i]) continue;
        const auto a = runs[i].find(col), b = other.runs[j].find(col);
        if (a == runs[i].end() || b == other.runs[j].end()) continue;
        s += a->second - b->second;
        ++k;
      }
    }
    if (n) *n = k;
    return k ? s / k : NAN;
  }
  double Mean(const std::string& col, int* n = nullptr) const {
    double s = 0;
    int k = 0;
    for (const auto& r : runs) {
      const auto it = r.find(col);
      if (it == r.end()) continue;
      s += it->second;
      ++k;
    }
    if (n) *n = k;
    return k ? s / k : NAN;
  }
  double Sd(const std::string& col) const {
    int n = 0;
    const double m = Mean(col, &n);
    if (n < 2) return NAN;
    double s = 0;
    for (const auto& r : runs) {
      const auto it = r.find(col);
      if (it != r.end()) s += (it->second - m) * (it->second - m);
    }
    return std::sqrt(s / (n - 1));
  }
};

// The paper's figures for experiments 1 and 2 (Tables 2-4; Table 2 and 3
// are experiment 1's, averaged over the three UAVs here).
const std::map<std::string, std::map<std::string, double>>& Paper() {
  static const std::map<std::string, std::map<std::string, double>> p = {
      {"experiment1",
       {{"roll_deg", 5.4},
        {"pitch_deg", 5.9},
        {"legs_deg", 5.4},
        {"detection", (0.931 + 0.883 + 0.887) / 3},
        {"raw_x", (0.036 + 0.037 + 0.037) / 3},
        {"raw_y", (0.023 + 0.041 + 0.051) / 3},
        {"raw_z", (0.038 + 0.044 + 0.040) / 3},
        {"raw_roll", (2.078 + 2.627 + 3.644) / 3},
        {"raw_pitch", (2.968 + 1.822 + 2.691) / 3},
        {"raw_yaw", (3.728 + 1.942 + 1.678) / 3},
        {"filtered_x", (0.017 + 0.019 + 0.014) / 3},
        {"filtered_y", (0.012 + 0.026 + 0.033) / 3},
        {"filtered_z", (0.026 + 0.029 + 0.023) / 3},
        {"filtered_roll", (1.272 + 1.302 + 3.048) / 3},
        {"filtered_pitch", (1.571 + 1.407 + 1.128) / 3},
        {"filtered_yaw", (3.305 + 1.363 + 0.891) / 3},
        {"attitude_roll", (1.11 + 1.14 + 1.39) / 3},
        {"attitude_pitch", (0.94 + 1.24 + 0.98) / 3},
        {"attitude_yaw", (10.52 + 8.62 + 8.12) / 3}}},
      {"experiment2",
       {{"roll_deg", 4.6}, {"pitch_deg", 5.9}, {"legs_deg", 5.3}, {"detection", (0.953 + 0.894 + 0.912) / 3}}},
  };
  return p;
}

struct TableSpec {
  std::string title;
  std::vector<std::pair<std::string, std::string>> columns;  // column, heading
  double scale_position = 1;                                 // m -> cm for Table 2's positions
  double ScaleOf(const std::string& column) const {
    const char axis = column.back();
    return scale_position != 1 && (axis == 'x' || axis == 'y' || axis == 'z') ? scale_position : 1;
  }
};

// The plots (scripts/fpr_plot_study.py with /usr/bin/python3 and Debian's
// matplotlib): installed next to the data, or in the source tree.
void Plot(const std::string& dir, const char* argv0) {
  const fs::path exe_dir = fs::absolute(argv0).parent_path();
  fs::path script;
  for (const fs::path& p :
       {exe_dir / "../share/fpr/scripts/fpr_plot_study.py", fs::path(FPR_SOURCE_DIR) / "scripts/fpr_plot_study.py"}) {
    if (fs::exists(p)) script = p.lexically_normal();
  }
  if (script.empty()) throw ConfigError("the plotting script fpr_plot_study.py is not installed (--no-plots)");
  if (!fs::exists("/usr/bin/python3")) {
    throw ConfigError("plots need /usr/bin/python3 with matplotlib (scripts/setup installs it); --no-plots");
  }
  const std::string log = dir + "/plots.txt";
  const io::ExitStatus s = io::RunProcess({"/usr/bin/python3", script.string(), dir}, {log, log}, 600.0);
  if (!s.Ok()) throw ConfigError("plotting failed (" + s.Describe() + "): see " + log + " (--no-plots skips them)");
}

int MergeRuns(const std::string& dir, const json& study);

// study.json, as fpr-study plan wrote it (an empty object when there is
// none), its keys' kinds checked. A json error names the file: each run's
// own metrics.json errors are that run's status (MergeRuns), so one escaping
// the merge is this file's (a key a budget needs, missing).
int Merge(const std::string& dir) {
  const std::string path = dir + "/study.json";
  try {
    json study = json::object();
    if (std::ifstream s(path); s) s >> study;
    if (!study.is_object()) throw ConfigError(path + ": not a JSON object");
    io::CheckJsonKinds(study, path, [](std::string_view key) -> std::optional<io::JsonKind> {
      if (key == "scenarios" || key == "pipelines" || key == "imperfections") return io::JsonKind::kStringArray;
      for (const char* name :
           {"format", "design", "seeds", "estimation", "sweep", "key", "what", "scenario", "realism"}) {
        if (key == name) return io::JsonKind::kString;
      }
      return std::nullopt;
    });
    return MergeRuns(dir, study);
  } catch (const json::exception& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

int MergeRuns(const std::string& dir, const json& study) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<PlanRow> rows = ReadPlan(dir);
  // results.csv: one row per plan line, in the plan's order.
  std::vector<std::map<std::string, double>> figures(rows.size());
  std::vector<std::string> status(rows.size());
  std::set<std::string> columns;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const std::string m = RunDir(dir, rows[k]) + "/metrics.json";
    // One bad run is that run's status, named on stderr; the merge goes on.
    const std::string why = NotDone(dir, rows[k]);
    if (why == "missing") {
      status[k] = fs::exists(RunDir(dir, rows[k]) + "/failed.txt") ? "failed" : "missing";
      continue;
    }
    if (!why.empty()) {
      status[k] = why.substr(0, why.find(':'));
      std::fprintf(stderr, "fpr-study merge: run %s %s\n", rows[k].id.c_str(), why.c_str());
      continue;
    }
    std::ifstream in(m);
    json j;
    try {
      in >> j;
      io::CheckMetricsJson(j, m);
      figures[k] = Figures(j);
    } catch (const json::exception& e) {
      status[k] = "corrupt";
      std::fprintf(stderr, "fpr-study merge: run %s corrupt: %s: %s\n", rows[k].id.c_str(), m.c_str(), e.what());
      continue;
    } catch (const ConfigError& e) {  // a key of the wrong kind, named
      status[k] = "corrupt";
      std::fprintf(stderr, "fpr-study merge: run %s corrupt: %s\n", rows[k].id.c_str(), e.what());
      continue;
    }
    status[k] = "done";
    for (const auto& [c, v] : figures[k]) columns.insert(c);
  }
  std::ostringstream csv;
  csv << "id,scenario,seed,pipeline,set,value,status";
  for (const std::string& c : columns) csv << ',' << c;
  csv << '\n';
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const PlanRow& r = rows[k];
    csv << r.id << ',' << r.scenario << ',' << r.seed << ',' << r.pipeline << ',' << r.set << ',' << r.value << ','
        << status[k];
    for (const std::string& c : columns) {
      const auto it = figures[k].find(c);
      csv << ',' << (it == figures[k].end() ? "" : Num(it->second, 6));
    }
    csv << '\n';
  }
  io::WriteFileAtomically(dir + "/results.csv", csv.str());

  // Groups: (scenario, pipeline, set, value) over seeds, in first-seen order.
  std::vector<std::string> order;
  std::map<std::string, Group> groups;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (status[k] != "done") continue;
    const std::string key = rows[k].scenario + "|" + rows[k].pipeline + "|" + rows[k].set + "|" + rows[k].value;
    if (!groups.count(key)) order.push_back(key);
    groups[key].runs.push_back(figures[k]);
    groups[key].seeds.push_back(rows[k].seed);
  }
  std::size_t done = 0;
  for (const std::string& s : status) done += s == "done";
  std::ostringstream md;
  md << "# Study " << fs::path(dir).filename().string() << "\n\n"
     << "Merged by `fpr-study merge " << dir << "`: " << done << " of " << rows.size() << " runs done";
  if (done < rows.size()) md << " (the others: results.csv's status column)";
  md << ". Each cell: the mean over seeds, with the standard deviation in brackets when there are two or more; "
        "a difference (an imperfection alone over ideal, all over all but one) is the mean of the per-seed "
        "differences, over the seeds both sides have.\n\n";
  const auto cell = [](const Group& g, const std::string& col, double scale) {
    const double m = g.Mean(col), s = g.Sd(col);
    return Num(scale * m, 3) + (std::isfinite(s) ? " (" + Num(scale * s, 2) + ")" : "");
  };
  const std::vector<TableSpec> tables = {
      {"Table 4: platform attitude and legs (RMSE, deg), detection",
       {{"roll_deg", "roll"},
        {"pitch_deg", "pitch"},
        {"legs_deg", "legs"},
        {"detection", "detection"},
        {"position_m", "position (m)"}}},
      {"Table 2: relative pose, raw (ArUco) and filtered (RMSE: cm, deg; mean of the drones)",
       {{"raw_x", "raw x"},
        {"raw_y", "raw y"},
        {"raw_z", "raw z"},
        {"raw_roll", "raw roll"},
        {"raw_pitch", "raw pitch"},
        {"raw_yaw", "raw yaw"},
        {"filtered_x", "filtered x"},
        {"filtered_y", "filtered y"},
        {"filtered_z", "filtered z"},
        {"filtered_roll", "filtered roll"},
        {"filtered_pitch", "filtered pitch"},
        {"filtered_yaw", "filtered yaw"}},
       100},
      {"Table 3: attitude tracking of the quadrotors (RMSE, deg; mean of the drones)",
       {{"attitude_roll", "roll"}, {"attitude_pitch", "pitch"}, {"attitude_yaw", "yaw"}}},
  };
  if (study.value("design", "") == "budget") {
    for (const std::string scenario : study.at("scenarios")) {
      for (const std::string pipeline : study.at("pipelines")) {
        const auto g = [&](const std::string& set) -> const Group* {
          const auto it = groups.find(scenario + "|" + pipeline + "|" + set + "|-");
          return it == groups.end() ? nullptr : &it->second;
        };
        if (!g("ideal") && !g("all")) continue;
        md << "## " << scenario << ", " << pipeline << " pipeline\n\n";
        for (const TableSpec& t : tables) {
          md << "### " << t.title << "\n\n| set |";
          for (const auto& [c, h] : t.columns) md << ' ' << h << " |";
          md << "\n|---|";
          for (std::size_t k = 0; k < t.columns.size(); ++k) md << "---|";
          md << "\n";
          const auto row = [&](const std::string& label, const Group* a, const Group* b, bool difference) {
            if (!a || (difference && !b)) return;
            md << "| " << label << " |";
            for (const auto& [c, h] : t.columns) {
              const double scale = t.ScaleOf(c);
              if (!difference) {
                md << ' ' << cell(*a, c, scale) << " |";
              } else {
                const double d = a->PairedDifference(*b, c);
                md << ' ' << (d >= 0 ? "+" : "") << Num(scale * d, 3) << " |";
              }
            }
            md << "\n";
          };
          row("ideal (no imperfection)", g("ideal"), nullptr, false);
          if (pipeline == "ours") {
            for (const std::string key : study.at("imperfections")) {
              row("+ " + key + " alone (over ideal)", g("only:" + key), g("ideal"), true);
            }
          }
          row("all (" + fs::path(study.value("realism", "")).stem().string() + ")", g("all"), nullptr, false);
          if (pipeline == "ours") {
            for (const std::string key : study.at("imperfections")) {
              row("all - all but " + key + " (its share)", g("all"), g("all-but:" + key), true);
            }
          }
          if (Paper().count(scenario)) {
            const auto& p = Paper().at(scenario);
            bool any = false;
            for (const auto& [c, h] : t.columns) any = any || p.count(c);
            if (any) {
              md << "| the paper |";
              for (const auto& [c, h] : t.columns) {
                md << ' ' << (p.count(c) ? Num(t.ScaleOf(c) * p.at(c), 3) : "-") << " |";
              }
              md << "\n";
            }
          }
          md << "\n";
        }
      }
    }
    // Our pipeline against the paper's on the same imperfect runs.
    md << "## Our pipeline against the paper's, all imperfections\n\n| scenario | figure | ours | paper's pipeline | "
          "ratio |\n|---|---|---|---|---|\n";
    for (const std::string scenario : study.at("scenarios")) {
      const auto a = groups.find(scenario + "|ours|all|-"), b = groups.find(scenario + "|paper|all|-");
      if (a == groups.end() || b == groups.end()) continue;
      for (const char* c :
           {"raw_x", "raw_y", "raw_z", "raw_roll", "raw_pitch", "filtered_x", "filtered_y", "filtered_z",
            "filtered_roll", "filtered_pitch", "roll_deg", "pitch_deg", "legs_deg", "detection", "position_m"}) {
        const double x = a->second.Mean(c), y = b->second.Mean(c);
        if (!std::isfinite(x) || !std::isfinite(y)) continue;
        md << "| " << scenario << " | " << c << " | " << Num(x, 3) << " | " << Num(y, 3) << " | " << Num(y / x, 3)
           << " |\n";
      }
    }
    md << "\n";
  } else if (study.value("design", "") == "sweep") {
    md << "## Sweep: " << study.value("what", "") << " (" << study.value("scenario", "") << ")\n\n"
       << "| value | runs | success | crashed | failsafe | detection (min) | roll | pitch | legs | position (m) | raw "
          "x (cm) | filtered x (cm) | force RMSE (N) | failure mode |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& key : order) {
      const Group& g = groups[key];
      const std::string value = key.substr(key.rfind('|') + 1);
      int n = static_cast<int>(g.runs.size());
      const double crashed = g.Mean("crashed");
      double failsafe_runs = 0;
      for (const auto& r : g.runs) failsafe_runs += r.count("failsafe_steps") && r.at("failsafe_steps") > 0;
      failsafe_runs /= n;
      const double success = g.runs.front().count("success") ? g.Mean("success") : 1 - crashed;
      std::string mode = "-";
      if (crashed > 0) {
        mode = "crash";
      } else if (failsafe_runs > 0) {
        mode = g.Mean("detection_min") < 0.5 ? "marker out of view: failsafe landing" : "failsafe landing";
      } else if (g.Mean("detection_min") < 0.9) {
        mode = "detections lost";
      } else if (g.Mean("stale_fraction") > 0.5) {
        mode = "peers' zeta stale (past the agents' timeout): each flies on its own";
      }
      md << "| " << value << " | " << n << " | " << Num(100 * success, 3) << " % | " << Num(100 * crashed, 3) << " % | "
         << Num(100 * failsafe_runs, 3) << " % | " << Num(g.Mean("detection_min"), 3) << " | " << cell(g, "roll_deg", 1)
         << " | " << cell(g, "pitch_deg", 1) << " | " << cell(g, "legs_deg", 1) << " | " << cell(g, "position_m", 1)
         << " | " << cell(g, "raw_x", 100) << " | " << cell(g, "filtered_x", 100) << " | " << cell(g, "force_rmse_n", 1)
         << " | " << mode << " |\n";
    }
    md << "\n";
  }
  io::WriteFileAtomically(dir + "/tables.md", md.str());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("merged %zu of %zu runs into %s/results.csv and %s/tables.md in %.2f s\n", done, rows.size(), dir.c_str(),
              dir.c_str(), wall);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Studies of many fpr-sim runs: plan, run (or GNU parallel, Slurm), merge into the error budget.",
               "fpr-study"};
  app.require_subcommand(1);
  PlanArgs p;
  CLI::App* plan = app.add_subcommand("plan", "write DIR/plan.tsv: one fpr-sim run per line");
  plan->add_option("--out", p.out, "the study's folder")->required();
  plan->add_option("--design", p.design,
                   "budget (scenario x seed x imperfection set: none, all, each alone, all but each) or sweep")
      ->check(CLI::IsMember({"budget", "sweep"}));
  plan->add_option("--scenario", p.scenarios, "scenarios (budget: experiment1 experiment2; sweep: the sweep's)");
  plan->add_option("--seeds", p.seeds, "seeds, as 1-5,9");
  plan->add_option("--realism", p.realism,
                   "the imperfection set (a file or a name in data/realism; sweep: off allowed)");
  plan->add_option("--estimation", p.estimation,
                   "vision (default) or noisy-truth (the camera's imperfections then refused)")
      ->check(CLI::IsMember({"vision", "noisy-truth"}));
  plan->add_option("--pipelines", p.pipelines, "budget: ours and/or paper (the paper's on none and all only)");
  std::string sweeps_help;
  for (const SweepSpec& s : Sweeps()) sweeps_help += s.name + " (" + s.what + "), ";
  plan->add_option("--sweep", p.sweep, "sweep: " + sweeps_help.substr(0, sweeps_help.size() - 2));
  plan->add_option("--values", p.values, "sweep: the values, comma-separated (default: the sweep's)");
  plan->add_option("--duration", p.duration,
                   "each run's duration, s, 1 to 86400 (default: the scenario's; sweeps 20, on experiment 1 its 45)")
      ->check(apps::Number(Range::Closed(1, 86400)));
  plan->add_flag("--force", p.force, "replace the folder's plan");

  std::string dir;
  int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  double timeout_s = 0;
  CLI::App* run = app.add_subcommand("run", "run the plan's unfinished runs with a local process pool");
  run->add_option("dir", dir, "the study's folder")->required();
  run->add_option("--jobs", jobs, "runs at once (default: the cores)")->check(CLI::PositiveNumber);
  run->add_option("--timeout", timeout_s, "kill a run after this long, s (0: never)")->check(CLI::NonNegativeNumber);

  int index = 0;
  std::string id;
  CLI::App* exec = app.add_subcommand("exec", "run one line of the plan (for GNU parallel and Slurm arrays)");
  exec->add_option("dir", dir, "the study's folder")->required();
  auto* opt_index = exec->add_option("--index", index, "its line, from 1")->check(CLI::PositiveNumber);
  auto* opt_id = exec->add_option("--id", id, "its id");
  opt_index->excludes(opt_id);

  int max_parallel = 100;
  CLI::App* scripts = app.add_subcommand("scripts", "write DIR/parallel.sh (GNU parallel) and DIR/slurm.sbatch");
  scripts->add_option("dir", dir, "the study's folder")->required();
  scripts->add_option("--max-parallel", max_parallel, "Slurm: array tasks at once")->check(CLI::PositiveNumber);

  bool no_plots = false;
  CLI::App* merge = app.add_subcommand("merge", "read the runs into DIR/results.csv, DIR/tables.md and PNG plots");
  merge->add_option("dir", dir, "the study's folder")->required();
  merge->add_flag("--no-plots", no_plots, "the tables only");

  apps::FiniteNumbers(app);
  FPR_PARSE(app, argc, argv);
  try {
    if (*plan) return Plan(p, argv[0]);
    if (*run) return Run(dir, jobs, timeout_s, argv[0]);
    if (*exec) {
      if (index == 0 && id.empty()) throw ConfigError("exec: --index or --id");
      return Exec(dir, index, id, argv[0]);
    }
    if (*scripts) return Scripts(dir, max_parallel, argv[0]);
    if (*merge) {
      const int code = Merge(dir);
      if (!no_plots) Plot(dir, argv[0]);
      return code;
    }
  } catch (const std::exception& e) {
    return apps::Fail("fpr-study", e);
  }
  return 0;
}
