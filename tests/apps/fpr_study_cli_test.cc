// fpr-study as a lab runs it: a plan, its runs by the local pool and by GNU
// parallel, the resume rule (finished runs skipped, a failed one recorded
// and nothing else lost), the merge (the same tables twice), the sweep's
// table, and the Slurm script (its syntax: no cluster here).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "../support/command.h"
#include "fpr/io/process.h"

namespace {

namespace fs = std::filesystem;
using fpr::test::CommandResult;
using fpr::test::ReadTextFile;
using fpr::test::RunTool;

int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

// A realism set of the plant's imperfections only (no camera: the runs fly
// on noisy truth, fast).
std::string PlantRealism() {
  const std::string path = fpr::test::TempPath("study_realism.yaml");
  std::ofstream(path) << "format: fpr-realism/1\nname: plant-only\nbattery: {thrust_loss_per_min: 0.05}\n"
                         "weak_rotor: {drone: 1, rotor: 2, factor: 0.9}\n";
  return path;
}

TEST(FprStudyCli, ABudgetPlanRunsResumesAndMergesTheSameTwice) {
  const std::string dir = fpr::test::FreshPath("study_budget");
  CommandResult r = RunTool("fpr-study", "plan --out " + dir +
                                             " --scenario hover --seeds 1-2 --duration 3 "
                                             "--estimation noisy-truth --pipelines ours --realism " +
                                             PlantRealism());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Per seed: ideal, all, and each of the 2 imperfections alone and left out.
  const std::string plan = ReadTextFile(dir + "/plan.tsv");
  EXPECT_EQ(Lines(plan), 1 + 2 * 6);
  EXPECT_NE(plan.find("\tonly:battery\t"), std::string::npos);
  EXPECT_NE(plan.find("\tall-but:weak_rotor\t"), std::string::npos);
  // A second plan into the same folder is refused without --force.
  EXPECT_EQ(RunTool("fpr-study", "plan --out " + dir + " --scenario hover").exit_code, 2);

  r = RunTool("fpr-study", "run " + dir + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("12 done, 0 failed"), std::string::npos) << r.out;
  // Run again: nothing to do. One run's result lost: only it runs.
  r = RunTool("fpr-study", "run " + dir);
  EXPECT_NE(r.out.find("12 runs, 12 done, 0 to run"), std::string::npos) << r.out;
  fs::remove(dir + "/runs/b00003/metrics.json");
  r = RunTool("fpr-study", "run " + dir);
  EXPECT_NE(r.out.find("1 to run"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 done, 0 failed"), std::string::npos) << r.out;

  ASSERT_EQ(RunTool("fpr-study", "merge " + dir).exit_code, 0);
  const std::string csv = ReadTextFile(dir + "/results.csv"), tables = ReadTextFile(dir + "/tables.md");
  EXPECT_EQ(Lines(csv), 1 + 12);
  EXPECT_EQ(csv.find(",missing,"), std::string::npos);
  EXPECT_NE(tables.find("| + battery alone (over ideal) |"), std::string::npos) << tables;
  EXPECT_NE(tables.find("| all - all but weak_rotor (its share) |"), std::string::npos) << tables;
  ASSERT_EQ(RunTool("fpr-study", "merge " + dir).exit_code, 0);
  EXPECT_EQ(ReadTextFile(dir + "/results.csv"), csv);
  EXPECT_EQ(ReadTextFile(dir + "/tables.md"), tables);
}

TEST(FprStudyCli, AFailedRunIsRecordedAndTheOthersAreKept) {
  const std::string dir = fpr::test::FreshPath("study_failing");
  fs::create_directories(dir);
  // Two lines by hand: one good, one whose scenario does not exist.
  std::ofstream(dir + "/plan.tsv") << "# fpr-study/1 plan\n"
                                      "a1\thover\t1\tours\tideal\t-\t--scenario\thover\t--duration\t3\n"
                                      "a2\tnowhere\t1\tours\tideal\t-\t--scenario\tnowhere\t--duration\t3\n";
  std::ofstream(dir + "/study.json") << "{\"design\": \"budget\", \"scenarios\": [\"hover\"], \"pipelines\": "
                                        "[\"ours\"], \"imperfections\": []}\n";
  const CommandResult r = RunTool("fpr-study", "run " + dir + " --jobs 2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(fs::exists(dir + "/runs/a1/metrics.json"));
  EXPECT_NE(ReadTextFile(dir + "/runs/a2/failed.txt").find("exit code 2"), std::string::npos);
  ASSERT_EQ(RunTool("fpr-study", "merge " + dir).exit_code, 0);
  EXPECT_NE(ReadTextFile(dir + "/results.csv").find("a2,nowhere,1,ours,ideal,-,failed"), std::string::npos);
  EXPECT_NE(ReadTextFile(dir + "/tables.md").find("1 of 2 runs done"), std::string::npos);
}

TEST(FprStudyCli, ASweepByGnuParallelAndTheSlurmScript) {
  const std::string dir = fpr::test::FreshPath("study_sweep");
  CommandResult r = RunTool("fpr-study", "plan --out " + dir +
                                             " --design sweep --sweep zeta_loss --values 0,0.5 "
                                             "--seeds 1 --duration 3 --estimation noisy-truth --realism off");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(RunTool("fpr-study", "scripts " + dir + " --max-parallel 8").exit_code, 0);
  const std::string slurm = ReadTextFile(dir + "/slurm.sbatch");
  EXPECT_NE(slurm.find("#SBATCH --array=1-2%8"), std::string::npos) << slurm;
  EXPECT_NE(slurm.find("exec '" + fs::absolute(dir).lexically_normal().string() + "' --index \"$SLURM_ARRAY_TASK_ID\""),
            std::string::npos)
      << slurm;
  EXPECT_EQ(fpr::test::RunCommand("bash -n " + dir + "/slurm.sbatch").exit_code, 0);
  EXPECT_EQ(fpr::test::RunCommand("bash -n " + dir + "/parallel.sh").exit_code, 0);
  if (fpr::test::RunCommand("command -v parallel").exit_code != 0) {
    GTEST_SKIP() << "GNU parallel is not installed (scripts/setup installs it)";
  }
  r = fpr::test::RunCommand("bash " + dir + "/parallel.sh -j 2");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::string tables = ReadTextFile(dir + "/tables.md");
  EXPECT_NE(tables.find("## Sweep: zeta loss"), std::string::npos) << tables;
  EXPECT_NE(tables.find("| 0.5 | 1 |"), std::string::npos) << tables;
  EXPECT_NE(ReadTextFile(dir + "/parallel.log").find("exec"), std::string::npos);
}

// A single-node Slurm cluster of the test's own (munged, slurmctld and
// slurmd on loopback ports of this process's, in its temp folder, each in
// its own process group and killed at the end): the generated job array
// runs the plan, and the merge finds every run.
TEST(FprStudyCli, TheSlurmArrayRunsThePlanOnASingleNodeCluster) {
  for (const char* tool : {"munged", "slurmctld", "slurmd", "sbatch"}) {
    if (fpr::test::RunCommand(std::string("command -v ") + tool).exit_code != 0) {
      GTEST_SKIP() << tool << " is not installed (scripts/setup installs Slurm and munge)";
    }
  }
  if (::geteuid() != 0) GTEST_SKIP() << "the test's own Slurm daemons run as root";
  if (!fs::exists("/etc/munge/munge.key")) GTEST_SKIP() << "no munge key (/etc/munge/munge.key)";
  const std::string dir = fpr::test::FreshPath("study_slurm");
  const std::string cluster = dir + "/cluster";
  fs::create_directories(cluster + "/state");
  fs::create_directories(cluster + "/spool");
  const int port = 20000 + static_cast<int>(::getpid() % 10000) * 2;
  char host[256] = "";
  ::gethostname(host, sizeof host);
  std::string node(host);
  node = node.substr(0, node.find('.'));
  const std::string socket = cluster + "/munge.socket";
  std::ofstream(cluster + "/slurm.conf")
      << "ClusterName=fprtest\nSlurmctldHost=" << node << "(127.0.0.1)\nSlurmUser=root\nSlurmdUser=root\n"
      << "SlurmctldPort=" << port << "\nSlurmdPort=" << port + 1 << "\nStateSaveLocation=" << cluster
      << "/state\nSlurmdSpoolDir=" << cluster << "/spool\nSlurmctldPidFile=" << cluster
      << "/slurmctld.pid\nSlurmdPidFile=" << cluster << "/slurmd.pid\nSlurmctldLogFile=" << cluster
      << "/slurmctld.log\nSlurmdLogFile=" << cluster << "/slurmd.log\nAuthType=auth/munge\nCredType=cred/munge\n"
      << "AuthInfo=socket=" << socket << "\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n"
      << "SwitchType=switch/none\nMpiDefault=none\nJobAcctGatherType=jobacct_gather/none\n"
      << "AccountingStorageType=accounting_storage/none\nSchedulerType=sched/backfill\nSelectType=select/cons_tres\n"
      << "SelectTypeParameters=CR_Core\nReturnToService=2\nNodeName=" << node
      << " NodeAddr=127.0.0.1 CPUs=2 RealMemory=8000 State=UNKNOWN\nPartitionName=test Nodes=" << node
      << " Default=YES MaxTime=INFINITE State=UP\n";
  const std::string env = "SLURM_CONF=" + cluster + "/slurm.conf ";
  ::setenv("SLURM_CONF", (cluster + "/slurm.conf").c_str(), 1);
  // The daemons, in the foreground of their own process groups: gone with
  // these objects, also when an assertion below returns early.
  fpr::io::ChildProcess munged = fpr::io::ChildProcess::Start(
      {"munged", "--foreground", "--force", "--socket=" + socket, "--pid-file=" + cluster + "/munged.pid",
       "--log-file=" + cluster + "/munged.log", "--seed-file=" + cluster + "/munged.seed"},
      {cluster + "/munged.out", cluster + "/munged.out"});
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  fpr::io::ChildProcess ctld =
      fpr::io::ChildProcess::Start({"slurmctld", "-D"}, {cluster + "/slurmctld.out", cluster + "/slurmctld.out"});
  std::this_thread::sleep_for(std::chrono::seconds(1));
  fpr::io::ChildProcess slurmd =
      fpr::io::ChildProcess::Start({"slurmd", "-D"}, {cluster + "/slurmd.out", cluster + "/slurmd.out"});
  bool idle = false;
  for (int k = 0; k < 40 && !idle; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
    idle = fpr::test::RunCommand(env + "sinfo -h -o %t").out.find("idle") != std::string::npos;
  }
  ASSERT_TRUE(idle) << "the test's Slurm node did not come up: " << ReadTextFile(cluster + "/slurmctld.log")
                    << ReadTextFile(cluster + "/slurmd.log");

  ASSERT_EQ(RunTool("fpr-study", "plan --out " + dir +
                                     "/study --design sweep --sweep zeta_loss --values 0,0.3,0.6 "
                                     "--seeds 1 --duration 3 --estimation noisy-truth --realism off")
                .exit_code,
            0);
  ASSERT_EQ(RunTool("fpr-study", "scripts " + dir + "/study").exit_code, 0);
  const CommandResult r = fpr::test::RunCommand(env + "timeout 120 sbatch --wait " + dir + "/study/slurm.sbatch");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err << ReadTextFile(cluster + "/slurmd.log");
  ASSERT_EQ(RunTool("fpr-study", "merge " + dir + "/study --no-plots").exit_code, 0);
  const std::string csv = ReadTextFile(dir + "/study/results.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;
  EXPECT_EQ(csv.find(",missing,"), std::string::npos) << csv;
}

}  // namespace
