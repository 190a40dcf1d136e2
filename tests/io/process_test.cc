// Child processes by argument vector: a path full of shell syntax is one
// argument and runs nothing; exit codes and signals come back as they are;
// a timeout stops the child's whole group; a ChildProcess dropped while its
// child runs leaves no process behind.
#include "fpr/io/process.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>

#include "../support/command.h"
#include "fpr/common/config.h"

namespace fpr::io {
namespace {

namespace fs = std::filesystem;

std::string Read(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Running or stopped, not a zombie waiting for a parent that (in a
// container) may never reap it.
bool Alive(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string pid_field, name, state;
  if (!(stat >> pid_field >> name >> state)) return false;
  return state != "Z" && state != "X";
}

TEST(Process, ShellSyntaxInAnArgumentIsJustText) {
  const std::string dir = test::FreshPath("process_shell");
  fs::create_directories(dir);
  const std::string hostile = dir + "/x';touch " + dir + "/PWNED;'$(touch " + dir + "/PWNED2)";
  const std::string out = dir + "/out.txt";
  const ExitStatus s = RunProcess({"printf", "%s", hostile}, {out, out});
  EXPECT_TRUE(s.Ok()) << s.Describe();
  EXPECT_EQ(Read(out), hostile);
  EXPECT_FALSE(fs::exists(dir + "/PWNED"));
  EXPECT_FALSE(fs::exists(dir + "/PWNED2"));
}

TEST(Process, ExitCodesSignalsAndStartFailuresAreReported) {
  EXPECT_EQ(RunProcess({"sh", "-c", "exit 3"}).code, 3);
  const ExitStatus killed = RunProcess({"sh", "-c", "kill -SEGV $$"});
  EXPECT_EQ(killed.signal, SIGSEGV);
  EXPECT_FALSE(killed.Ok());
  EXPECT_NE(killed.Describe().find("signal 11"), std::string::npos) << killed.Describe();
  try {
    ChildProcess::Start({"/no/such/program"});
    ADD_FAILURE() << "a missing program started";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/program"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ChildProcess::Start({"true"}, {"/no/such/dir/out.txt", ""}), ConfigError);
}

TEST(Process, ATimeoutStopsTheChildAndWhatItStarted) {
  const std::string dir = test::FreshPath("process_timeout");
  fs::create_directories(dir);
  // The child starts a grandchild and writes its pid; both sleep.
  const std::string pidfile = dir + "/grandchild.pid";
  const ExitStatus s = RunProcess({"sh", "-c", "sleep 30 & echo $! > " + pidfile + "; wait"}, {}, 0.5);
  EXPECT_TRUE(s.timed_out);
  const pid_t grandchild = std::stoi(Read(pidfile));
  // Reaped by init once killed; give it a moment.
  for (int k = 0; k < 100 && Alive(grandchild); ++k) ::usleep(10000);
  EXPECT_FALSE(Alive(grandchild)) << "grandchild " << grandchild << " survived its group's timeout";
}

TEST(Process, DroppingARunningChildKillsIt) {
  pid_t pid = -1;
  {
    ChildProcess c = ChildProcess::Start({"sleep", "30"});
    pid = c.pid();
    EXPECT_TRUE(c.running());
    EXPECT_FALSE(c.Wait(0.05));  // still running
  }
  EXPECT_FALSE(Alive(pid));  // killed and reaped: not even a zombie
}

}  // namespace
}  // namespace fpr::io
