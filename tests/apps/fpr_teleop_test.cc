// fpr-teleop as the operator uses it: the keyboard in a terminal (a
// pseudo-terminal here, the kernel's tty as a terminal emulator gives it),
// a script, and a bad script; what it sends is read back on DDS as a drone
// reads it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/joystick.h>
#include <pty.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "../support/command.h"
#include "fpr/comms/dds.h"
#include "fpr/io/clock.h"
#include "fpr/io/process.h"

namespace fpr {
namespace {

const std::string kTeleop = std::string(FPR_BINARY_DIR) + "/bin/fpr-teleop";
const std::string kRobot = std::string(FPR_SOURCE_DIR) + "/data/robots/ls2n-fpr.yaml";

int PinnedDomain() {
  ::setenv("CYCLONEDDS_URI", comms::kLoopbackOnlyConfig, 1);
  return 10 + ::getpid() % 200;
}

// Drone 0's end: what reaches it.
struct Drone {
  comms::DdsParticipant participant;
  comms::DdsTransport transport;
  std::vector<control::OperatorActionMessage> actions;
  std::optional<control::OperatorCommand> reference;
  explicit Drone(int domain) : participant(domain), transport(participant, Config()) {}
  static comms::DdsTransportConfig Config() {
    comms::DdsTransportConfig c;
    c.self = 0;
    c.unix_minus_monotonic_ns = io::UnixMinusMonotonicNs();
    return c;
  }
  // Takes what came until `done` or `timeout_s`.
  bool Until(const std::function<bool()>& done, double timeout_s) {
    const TimeNs end = io::MonotonicNs() + NsFromSeconds(timeout_s);
    while (io::MonotonicNs() < end) {
      transport.DeliverUntil(
          io::MonotonicNs(), [](int, const control::InformationVector&) {},
          [&](int, const control::OperatorCommand& c) { reference = c; });
      transport.TakeActions(io::MonotonicNs(), [&](const control::OperatorActionMessage& a) { actions.push_back(a); });
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
};

TEST(FprTeleop, TheKeyboardInATerminal) {
  const int domain = PinnedDomain();
  Drone drone(domain);
  int master = -1, slave = -1;
  char name[256] = {};
  ASSERT_EQ(::openpty(&master, &slave, name, nullptr, nullptr), 0);
  const std::string out = test::TempPath("teleop_keyboard.out");
  io::ChildProcess teleop = io::ChildProcess::Start(
      {kTeleop, "--robot", kRobot, "--security", "off", "--domain", std::to_string(domain)}, {out, out, name});
  ASSERT_TRUE(drone.Until([&] { return drone.reference.has_value(); }, 20.0)) << test::ReadTextFile(out);
  EXPECT_EQ(drone.reference->reference.q_d.size(), 10) << "7 + n";
  const auto type = [&](const std::string& keys) {
    ASSERT_EQ(::write(master, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  };
  type("A");
  ASSERT_TRUE(drone.Until([&] { return !drone.actions.empty(); }, 5.0));
  EXPECT_EQ(drone.actions.back().action, control::OperatorAction::kArm);
  EXPECT_EQ(drone.actions.back().drone, -1) << "to every drone";
  type("uuu");  // up at 0.15 m/s
  EXPECT_TRUE(drone.Until([&] { return drone.reference && drone.reference->reference.nu_d(2) > 0.05; }, 5.0))
      << "the climb asked, through eq. 27's filter";
  type("L");
  ASSERT_TRUE(drone.Until([&] { return drone.actions.size() >= 2; }, 5.0));
  EXPECT_EQ(drone.actions.back().action, control::OperatorAction::kLand);
  EXPECT_GT(drone.actions.back().seq, drone.actions.front().seq);
  type("x");
  const std::optional<io::ExitStatus> s = teleop.Wait(10.0);
  ASSERT_TRUE(s.has_value()) << "x quits";
  EXPECT_TRUE(s->Ok()) << s->Describe() << "\n" << test::ReadTextFile(out);
  EXPECT_NE(test::ReadTextFile(out).find("A arm  L land  K kill"), std::string::npos) << "the keys are shown";
  ::close(master);
  ::close(slave);
}

TEST(FprTeleop, AScriptAddressesOneDroneOrAll) {
  const int domain = PinnedDomain();
  Drone drone(domain);
  const std::string script = test::TempPath("teleop_script.yaml");
  std::ofstream(script) << "format: fpr-teleop-script/1\nsteps:\n"
                        << "  - {t: 1.0, action: arm}\n"
                        << "  - {t: 1.2, action: kill, drone: 1}\n"
                        << "  - {t: 1.4, action: land, drone: 0}\n"
                        << "  - {t: 2.0, action: end}\n";
  const test::CommandResult r = test::RunTool(
      "fpr-teleop", "--robot " + kRobot + " --security off --domain " + std::to_string(domain) + " --script " + script);
  // RunTool waits; the actions were reliable and are still in the reader.
  drone.Until([&] { return drone.actions.size() >= 2; }, 5.0);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(drone.actions.size(), 2u) << "drone 1's kill is not drone 0's";
  EXPECT_EQ(drone.actions[0].action, control::OperatorAction::kArm);
  EXPECT_EQ(drone.actions[1].action, control::OperatorAction::kLand);
  EXPECT_EQ(drone.actions[1].drone, 0);
}

// A Linux joystick (joydev's js_event records; a FIFO plays the device):
// the stick's axis 1 forward asks for the platform to move forward, button 0
// arms, buttons 4 and 5 together kill.
TEST(FprTeleop, AJoystick) {
  const int domain = PinnedDomain();
  Drone drone(domain);
  const std::string fifo = test::TempPath("js0");
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string out = test::TempPath("teleop_joystick.out");
  io::ChildProcess teleop = io::ChildProcess::Start({kTeleop, "--robot", kRobot, "--security", "off", "--domain",
                                                     std::to_string(domain), "--joystick", fifo, "--duration", "20"},
                                                    {out, out});
  const int js = ::open(fifo.c_str(), O_WRONLY);  // blocks until fpr-teleop opens it
  ASSERT_GE(js, 0);
  const auto event = [&](std::uint8_t type, std::uint8_t number, std::int16_t value) {
    js_event e{};
    e.time = 0;
    e.value = value;
    e.type = type;
    e.number = number;
    ASSERT_EQ(::write(js, &e, sizeof e), static_cast<ssize_t>(sizeof e));
  };
  event(JS_EVENT_AXIS | JS_EVENT_INIT, 1, 0);  // the initial state: no action
  event(JS_EVENT_AXIS, 1, -32767);             // stick forward
  EXPECT_TRUE(drone.Until([&] { return drone.reference && drone.reference->reference.nu_d(0) > 0.05; }, 10.0))
      << test::ReadTextFile(out);
  EXPECT_TRUE(drone.actions.empty()) << "moving the stick is no action";
  event(JS_EVENT_BUTTON, 0, 1);
  ASSERT_TRUE(drone.Until([&] { return !drone.actions.empty(); }, 5.0));
  EXPECT_EQ(drone.actions.back().action, control::OperatorAction::kArm);
  event(JS_EVENT_BUTTON, 4, 1);
  event(JS_EVENT_BUTTON, 5, 1);
  ASSERT_TRUE(drone.Until([&] { return drone.actions.size() >= 2; }, 5.0));
  EXPECT_EQ(drone.actions.back().action, control::OperatorAction::kKill);
  ::close(js);
  teleop.Signal(SIGINT);
  const std::optional<io::ExitStatus> s = teleop.Wait(10.0);
  ASSERT_TRUE(s.has_value());
  EXPECT_TRUE(s->Ok()) << s->Describe();
}

// A joystick must be a joystick: a folder, a regular file or /dev/null
// would read as a stick at rest (issue 29).
TEST(FprTeleop, WhatIsNoJoystickIsRefused) {
  const std::string file = test::TempPath("not_a_joystick");
  std::ofstream(file) << "x";
  for (const std::string& path : {std::string("/dev/null"), file, testing::TempDir()}) {
    const std::string out = test::TempPath("teleop_nojs.out");
    const io::ExitStatus s = io::RunProcess(
        {kTeleop, "--robot", kRobot, "--security", "off", "--joystick", path, "--duration", "5"}, {out, out}, 30.0);
    EXPECT_EQ(s.code, 2) << path << ": " << s.Describe();
    const std::string text = test::ReadTextFile(out);
    EXPECT_NE(text.find("not a Linux joystick"), std::string::npos) << path << ": " << text;
  }
}

TEST(FprTeleop, ABadScriptIsNamed) {
  const std::string script = test::TempPath("teleop_bad.yaml");
  std::ofstream(script) << "format: fpr-teleop-script/1\nsteps:\n  - {t: 1.0, action: jump}\n";
  const test::CommandResult r = test::RunTool("fpr-teleop", "--robot " + kRobot + " --security off --script " + script);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("teleop_bad.yaml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("jump"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace fpr
