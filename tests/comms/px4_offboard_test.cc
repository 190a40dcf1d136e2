// The PX4 offboard client over a real UDP socket against a PX4 stand-in
// written on node-mavlink (tests/comms/px4_standin.js), which acts by PX4's
// rules: OFFBOARD refused without a setpoint stream, left when the stream
// stops for COM_OF_LOSS_T, arming ACKed, every frame's signature checked when
// a key is set, its boot clock drifting.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <filesystem>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <thread>

#include "fpr/common/config.h"
#include "fpr/comms/link.h"
#include "fpr/comms/px4_client.h"
#include "fpr/io/clock.h"
#include "fpr/io/process.h"
#include "mavlink_peer.h"

namespace fpr::comms {
namespace {

fpr::TimeNs Now() { return fpr::io::MonotonicNs(); }

TimeNs UnixMinusMonotonic() { return io::UnixMinusMonotonicNs(); }

int FreeUdpPort() {
  // Bind udp://127.0.0.1:0 is not a URL we accept; find a port by probing.
  for (int port = 20000 + (::getpid() % 20000);; ++port) {
    try {
      OpenLink("udp://127.0.0.1:" + std::to_string(port));
      return port;
    } catch (const ConfigError&) {
    }
  }
}

// The client on its link, with the stand-in started on the other end.
class Flight {
 public:
  Flight(const std::vector<std::string>& standin_options, const Px4ClientConfig& config)
      : port_(FreeUdpPort()),
        link_(OpenLink("udp://127.0.0.1:" + std::to_string(port_))),
        client_(config, [this](std::span<const std::uint8_t> b) { link_->Write(b); }) {
    client_.on_event([this](TimeNs, const std::string& e) { events_.push_back(e); });
    std::vector<std::string> argv = {FPR_NODE_EXECUTABLE, std::string(FPR_SOURCE_DIR) + "/tests/comms/px4_standin.js",
                                     FPR_NPM_MODULES,     std::to_string(port_),
                                     "--duration",        "60"};
    argv.insert(argv.end(), standin_options.begin(), standin_options.end());
    report_ = testing::TempDir() + "px4_standin_" + std::to_string(::getpid()) + "_" + std::to_string(port_) + ".out";
    standin_.emplace(io::ChildProcess::Start(argv, {report_, report_}));
  }

  // Runs the client's loop (read, tick, `each` every 20 ms) until `done` or
  // `timeout_s`; returns whether done.
  bool RunUntil(const std::function<bool()>& done, double timeout_s, const std::function<void(TimeNs)>& each = {}) {
    const TimeNs end = Now() + NsFromSeconds(timeout_s);
    std::array<std::uint8_t, 2048> buffer{};
    while (Now() < end) {
      for (std::size_t n; (n = link_->Read(buffer)) > 0;) {
        client_.HandleBytes(std::span<const std::uint8_t>(buffer.data(), n), Now());
      }
      const TimeNs t = Now();
      client_.Tick(t);
      if (each && t - last_each_ >= 20'000'000) {
        each(t);
        last_each_ = t;
      }
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    return false;
  }

  // Stops the stand-in and returns what it saw.
  nlohmann::json Report() {
    standin_->Signal(SIGTERM);
    const auto status = standin_->Wait(10.0);
    EXPECT_TRUE(status && status->Ok()) << (status ? status->Describe() : "still running");
    std::ifstream in(report_);
    std::string line, last;
    while (std::getline(in, line)) last = line;
    try {
      return nlohmann::json::parse(last);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "the stand-in's report '" << last << "': " << e.what();
      return {};
    }
  }

  Px4Client& client() { return client_; }
  const std::vector<std::string>& events() const { return events_; }

 private:
  int port_;
  std::unique_ptr<Link> link_;
  Px4Client client_;
  std::optional<io::ChildProcess> standin_;
  std::string report_;
  std::vector<std::string> events_;
  TimeNs last_each_ = 0;
};

using State = CommandStatus::State;

TEST(Px4Offboard, TheOffboardSequenceAgainstThePx4StandIn) {
  Px4ClientConfig config;
  config.attitude_rate_hz = 250;
  config.imu_rate_hz = 50;
  Flight f({"--loss-timeout", "0.5", "--drift-ppm", "500"}, config);
  Px4Client& c = f.client();

  // Heard, streams asked for and coming, the clock mapped.
  long attitude_at_start = 0;
  ASSERT_TRUE(f.RunUntil(
      [&] {
        return c.status().connected && c.clock().converged() && c.counters().imu_in > 0 && c.counters().odometry_in > 0;
      },
      10.0))
      << "heard " << c.status().heard << ", time sync " << c.clock().used();
  attitude_at_start = c.counters().attitude_in;
  f.RunUntil([] { return false; }, 1.0);
  const long attitude_per_s = c.counters().attitude_in - attitude_at_start;
  EXPECT_GT(attitude_per_s, 150) << "asked for 250 Hz (node's timers give a few ms less)";

  // The stand-in's attitude (heading 30 degrees, pitch 5 up) in our frames:
  // the nose points north-east and up, in north-west-up: (+, -, +).
  ASSERT_TRUE(c.last_attitude());
  const AttitudeSample& a = *c.last_attitude();
  const double d = std::numbers::pi / 180;
  const Eigen::Vector3d nose = a.q_OB * Eigen::Vector3d::UnitX();
  EXPECT_TRUE(nose.isApprox(
      Eigen::Vector3d(std::cos(30 * d) * std::cos(5 * d), -std::sin(30 * d) * std::cos(5 * d), std::sin(5 * d)), 1e-6))
      << nose.transpose();
  EXPECT_TRUE(a.w_B.isApprox(Eigen::Vector3d(0.1, -0.2, -0.3), 1e-6));
  ASSERT_TRUE(c.last_velocity()) << "ODOMETRY asked for and received";
  EXPECT_TRUE(c.last_velocity()->v_WB_B.isApprox(Eigen::Vector3d(0.5, -0.2, 0.1), 1e-6));
  EXPECT_TRUE(c.streams_configured());
  // Its stamp, from PX4's drifting boot clock, on ours: just before its
  // arrival (loopback and node's event loop take well under 5 ms).
  EXPECT_TRUE(a.time_mapped);
  const TimeNs age = Now() - a.t_ns;
  EXPECT_GT(age, -1'000'000);
  EXPECT_LT(age, 20'000'000);

  // OFFBOARD without a stream: refused.
  c.RequestOffboard(Now());
  ASSERT_TRUE(f.RunUntil([&] { return c.mode_status().state != State::kPending; }, 5.0));
  EXPECT_EQ(c.mode_status().state, State::kRejected);
  EXPECT_EQ(c.mode_status().result, mav::kResultTemporarilyRejected);
  EXPECT_FALSE(c.status().offboard());

  // Stream at 50 Hz, arm, then OFFBOARD: both accepted and shown in the heartbeat.
  const Eigen::Quaterniond q_OB(Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));  // nose east
  auto stream = [&](TimeNs t) { c.SendSetpoint(t, q_OB, 0.42); };
  f.RunUntil([] { return false; }, 1.2, stream);
  c.RequestArm(Now());
  ASSERT_TRUE(f.RunUntil([&] { return c.arm_status().state != State::kPending && c.status().armed; }, 5.0, stream));
  EXPECT_EQ(c.arm_status().state, State::kAccepted);
  c.RequestOffboard(Now());
  ASSERT_TRUE(
      f.RunUntil([&] { return c.mode_status().state != State::kPending && c.status().offboard(); }, 5.0, stream));
  EXPECT_EQ(c.mode_status().state, State::kAccepted);

  // A disarm in OFFBOARD at 0.42 thrust is denied (not landed); the stream stops: PX4
  // leaves OFFBOARD after its loss timeout (0.5 s) and says so in its next
  // heartbeat.
  c.RequestDisarm(Now());
  ASSERT_TRUE(f.RunUntil([&] { return c.arm_status().state != State::kPending; }, 5.0, stream));
  EXPECT_EQ(c.arm_status().result, mav::kResultDenied);
  const TimeNs stopped = Now();
  ASSERT_TRUE(f.RunUntil([&] { return !c.status().offboard(); }, 5.0));
  const double left_after_s = SecondsFromNs(Now() - stopped);
  EXPECT_GT(left_after_s, 0.45);
  EXPECT_LT(left_after_s, 0.5 + 0.3) << "the stand-in says so at once";
  c.RequestDisarm(Now());
  ASSERT_TRUE(f.RunUntil([&] { return !c.status().armed; }, 5.0));

  const nlohmann::json seen = f.Report();
  EXPECT_EQ(seen["bad_type_mask"], 0);
  EXPECT_EQ(seen["wrong_target"], 0);
  EXPECT_EQ(seen["offboard_entered"], 1);
  EXPECT_EQ(seen["offboard_lost"], 1);
  EXPECT_EQ(seen["companion_type"], mav::kTypeOnboardController);
  EXPECT_EQ(seen["intervals"]["31"], 4000);
  EXPECT_EQ(seen["intervals"]["105"], 20000);
  EXPECT_EQ(seen["intervals"]["331"], 20000);
  EXPECT_GE(seen["setpoints"].get<long>(), 55) << "1.2 s at 50 Hz before arming, and more after";
  EXPECT_EQ(seen["setpoints"].get<long>(), c.counters().setpoints) << "none lost on loopback";
  EXPECT_NEAR(seen["last_thrust"].get<double>(), 0.42, 1e-6);
  // What node-mavlink decoded: nose east in NED is a heading of +90 degrees.
  const std::vector<double> q = seen["last_q"].get<std::vector<double>>();
  ASSERT_EQ(q.size(), 4u);
  const Eigen::Quaterniond q_ned(q[0], q[1], q[2], q[3]);
  EXPECT_TRUE((q_ned * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-6));
  EXPECT_GT(seen["timesync_answered"].get<long>(), 5);
}

SigningKey TestKey() {
  // The stand-in's key for the passphrase "fpr test key", as node-mavlink derives it.
  const std::vector<std::uint8_t> k = test::FromHex(test::Peer({"signed", "1700000000000"}).at(0));
  SigningKey key{};
  std::copy(k.begin(), k.end(), key.begin());
  return key;
}

TEST(Px4Offboard, SignedBothWays) {
  Px4ClientConfig config;
  config.signing_key = TestKey();
  config.unix_minus_monotonic_ns = UnixMinusMonotonic();
  Flight f({"--key", "fpr test key"}, config);
  Px4Client& c = f.client();
  ASSERT_TRUE(f.RunUntil([&] { return c.status().connected && c.clock().converged(); }, 10.0));
  c.RequestArm(Now());
  ASSERT_TRUE(f.RunUntil([&] { return c.status().armed; }, 5.0));
  const nlohmann::json seen = f.Report();
  EXPECT_EQ(seen["rejected_signature"], 0);
  EXPECT_EQ(seen["replayed"], 0);
  EXPECT_GT(seen["frames"].get<long>(), 5);
  EXPECT_GT(c.signing_counters()->accepted, 5);
  EXPECT_EQ(c.signing_counters()->bad_signature + c.signing_counters()->unsigned_frames +
                c.signing_counters()->replayed + c.signing_counters()->stale,
            0);
}

// Provisioning against node-mavlink: an unsigned link, SETUP_SIGNING (its
// layout is node-mavlink's, comms_mavlink_messages_test), then signed both
// ways with the new key, the arm taken.
TEST(Px4Offboard, SetupSigningProvisionsTheKeyThenBothSidesSign) {
  Px4ClientConfig config;
  config.unix_minus_monotonic_ns = UnixMinusMonotonic();
  Flight f({}, config);
  Px4Client& c = f.client();
  ASSERT_TRUE(f.RunUntil([&] { return c.status().heard; }, 10.0));
  SigningKey key{};
  for (std::size_t k = 0; k < key.size(); ++k) key[k] = static_cast<std::uint8_t>(3 * k + 9);
  c.ProvisionSigning(Now(), key);
  ASSERT_TRUE(f.RunUntil([&] { return c.signing_counters()->accepted > 20 && c.clock().converged(); }, 10.0))
      << "the stand-in signs with the provisioned key";
  c.RequestArm(Now());
  ASSERT_TRUE(f.RunUntil([&] { return c.status().armed; }, 5.0));
  const nlohmann::json seen = f.Report();
  EXPECT_EQ(seen["signing_setups"], 1);
  // The three unsigned copies of SETUP_SIGNING: the first gives the key, the
  // two after it are unsigned frames to a vehicle that now signs, refused.
  // Everything else the client sent after them was signed with the key.
  EXPECT_LE(seen["rejected_signature"].get<long>(), 2);
  EXPECT_GT(seen["frames"].get<long>(), 5);  // and the arm among them, signed (armed above)
  EXPECT_EQ(seen["replayed"], 0);
  EXPECT_EQ(c.signing_counters()->bad_signature, 0);
}

// A lab's provisioning as a command: fpr-keys mavlink-key, then
// fpr-keys mavlink-setup against the stand-in, which takes the key and from
// then on signs (fpr-keys waits for a frame signed with it).
TEST(Px4Offboard, FprKeysMavlinkSetupGivesTheAutopilotItsKey) {
  const std::string dir = testing::TempDir() + "fpr_keys_mavlink_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string key = dir + "/autopilot.key", out = dir + "/fpr-keys.out";
  const std::string keys = std::string(FPR_BINARY_DIR) + "/bin/fpr-keys";
  ASSERT_TRUE(io::RunProcess({keys, "mavlink-key", "--out", key, "--force"}, {out, out}, 20.0).Ok());
  struct stat st {};
  ASSERT_EQ(::stat(key.c_str(), &st), 0);
  EXPECT_EQ(st.st_size, 32);
  EXPECT_EQ(st.st_mode & 0777, 0600u) << "owner-only";
  EXPECT_FALSE(io::RunProcess({keys, "mavlink-key", "--out", key}, {out, out}, 20.0).Ok()) << "not overwritten";
  const int port = FreeUdpPort();
  const std::string report = dir + "/standin.out";
  io::ChildProcess standin =
      io::ChildProcess::Start({FPR_NODE_EXECUTABLE, std::string(FPR_SOURCE_DIR) + "/tests/comms/px4_standin.js",
                               FPR_NPM_MODULES, std::to_string(port), "--duration", "60"},
                              {report, report});
  const io::ExitStatus s = io::RunProcess(
      {keys, "mavlink-setup", "--url", "udp://127.0.0.1:" + std::to_string(port), "--key", key, "--timeout", "20"},
      {out, out}, 40.0);
  std::ifstream said(out);
  const std::string text((std::istreambuf_iterator<char>(said)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(s.Ok()) << s.Describe() << "\n" << text;
  EXPECT_NE(text.find("signs with the key now"), std::string::npos) << text;
  standin.Signal(SIGTERM);
  standin.Wait(10.0);
  std::ifstream in(report);
  std::string line, last;
  while (std::getline(in, line)) last = line;
  const nlohmann::json seen = nlohmann::json::parse(last, nullptr, false);
  ASSERT_FALSE(seen.is_discarded()) << last;
  EXPECT_EQ(seen["signing_setups"], 1);
}

TEST(Px4Offboard, AWrongKeyIsRefusedBothWays) {
  Px4ClientConfig config;
  config.signing_key = TestKey();
  (*config.signing_key)[0] ^= 1;
  config.unix_minus_monotonic_ns = UnixMinusMonotonic();
  Flight f({"--key", "fpr test key"}, config);
  Px4Client& c = f.client();
  c.RequestArm(Now());
  f.RunUntil([&] { return c.arm_status().state != State::kPending; }, 3.0);
  EXPECT_EQ(c.arm_status().state, State::kTimedOut);
  EXPECT_FALSE(c.status().heard) << "its frames fail our check";
  EXPECT_GT(c.signing_counters()->bad_signature, 0);
  const nlohmann::json seen = f.Report();
  EXPECT_EQ(seen["frames"], 0) << "ours fail its check";
  EXPECT_GT(seen["rejected_signature"].get<long>(), 3);
  EXPECT_EQ(seen["armed_ever"], false);
}

}  // namespace
}  // namespace fpr::comms
