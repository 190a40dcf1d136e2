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

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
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
      PumpLink(tap_, client_, buffer, Now(), [this](const std::string& e) { peer_events_.push_back(e); });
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
  // The link's peer lines (PumpLink).
  const std::vector<std::string>& peer_events() const { return peer_events_; }
  const Link& link() const { return *link_; }
  int port() const { return port_; }
  // Every datagram read, in order: what an eavesdropper on the link has.
  const std::vector<std::vector<std::uint8_t>>& captured() const { return tap_.captured; }

 private:
  // The link, with a copy of each datagram read kept.
  struct Tap final : Link {
    explicit Tap(std::unique_ptr<Link>& l) : inner(l) {}
    std::size_t Read(std::span<std::uint8_t> b) override {
      const std::size_t n = inner->Read(b);
      if (n > 0) captured.emplace_back(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n));
      return n;
    }
    bool Write(std::span<const std::uint8_t> b) override { return inner->Write(b); }
    int fd() const override { return inner->fd(); }
    bool has_peer() const override { return inner->has_peer(); }
    std::string Describe() const override { return inner->Describe(); }
    std::optional<std::string> Vouch(TimeNs t, bool a, TimeNs h) override { return inner->Vouch(t, a, h); }
    bool Admits(TimeNs t, bool s, TimeNs h) override { return inner->Admits(t, s, h); }
    bool LearnsPeer() const override { return inner->LearnsPeer(); }
    std::unique_ptr<Link>& inner;
    std::vector<std::vector<std::uint8_t>> captured;
  };
  int port_;
  std::unique_ptr<Link> link_;
  Tap tap_{link_};
  Px4Client client_;
  std::optional<io::ChildProcess> standin_;
  std::string report_;
  std::vector<std::string> events_, peer_events_;
  TimeNs last_each_ = 0;
};

// A stranger on the machine: its own UDP socket, sending to the client's
// port; it counts what comes back to it.
class Stranger {
 public:
  explicit Stranger(int port) : fd_(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(port));
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~Stranger() { ::close(fd_); }
  void Send(std::span<const std::uint8_t> bytes) {
    ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
    ++sent_;
  }
  // Bytes received from the client so far.
  long Received() {
    std::array<std::uint8_t, 2048> b{};
    for (ssize_t n; (n = ::recv(fd_, b.data(), b.size(), 0)) > 0;) received_ += n;
    return received_;
  }
  long sent() const { return sent_; }

 private:
  int fd_;
  sockaddr_in to_{};
  long sent_ = 0, received_ = 0;
};

// Forged PX4 heartbeats from system 1, component 1: armed, in OFFBOARD.
std::span<const std::uint8_t> ForgedHeartbeat(FrameWriter& w) {
  Heartbeat h;
  h.type = 2;
  h.autopilot = mav::kAutopilotPx4;
  h.base_mode = mav::kModeFlagArmed | mav::kModeFlagCustom;
  h.custom_mode = static_cast<std::uint32_t>(mav::kPx4MainModeOffboard) << 16;
  h.system_status = mav::kStateActive;
  return w.Encode(h, UnixMinusMonotonic() + Now());
}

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

  // No local position: an arm in POSCTL is denied.
  c.RequestArm(Now());
  ASSERT_TRUE(f.RunUntil([&] { return c.arm_status().state != State::kPending; }, 5.0));
  EXPECT_EQ(c.arm_status().result, mav::kResultDenied);
  EXPECT_FALSE(c.status().armed);

  // Stream at 50 Hz, OFFBOARD, then arm in it: both accepted; armed known
  // from the ACK and then in the heartbeat.
  const Eigen::Quaterniond q_OB(Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));  // nose east
  auto stream = [&](TimeNs t) { c.SendSetpoint(t, q_OB, 0.42); };
  f.RunUntil([] { return false; }, 1.2, stream);
  c.RequestOffboard(Now());
  ASSERT_TRUE(
      f.RunUntil([&] { return c.mode_status().state != State::kPending && c.status().offboard(); }, 5.0, stream));
  EXPECT_EQ(c.mode_status().state, State::kAccepted);
  c.RequestArm(Now());
  ASSERT_TRUE(f.RunUntil([&] { return c.arm_status().state != State::kPending; }, 5.0, stream));
  EXPECT_EQ(c.arm_status().state, State::kAccepted);
  EXPECT_TRUE(c.status().armed) << "from the ACK";
  ASSERT_TRUE(f.RunUntil([&] { return c.status().landed_state == ExtendedSysState::kInAir; }, 5.0, stream));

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
  // In its failsafe it lands (its detector: a second of AUTO.LAND) and says
  // so; then the disarm is taken.
  ASSERT_TRUE(f.RunUntil([&] { return c.status().landed(); }, 5.0));
  c.RequestDisarm(Now());
  ASSERT_TRUE(f.RunUntil([&] { return !c.status().armed; }, 5.0));

  const nlohmann::json seen = f.Report();
  EXPECT_EQ(seen["arm_denied"], 1);
  EXPECT_EQ(seen["disarm_denied"], 1);
  EXPECT_EQ(seen["disarmed_in_air"], 0);
  EXPECT_EQ(seen["bad_type_mask"], 0);
  EXPECT_EQ(seen["wrong_target"], 0);
  EXPECT_EQ(seen["offboard_entered"], 1);
  EXPECT_EQ(seen["offboard_lost"], 1);
  EXPECT_EQ(seen["companion_type"], mav::kTypeOnboardController);
  EXPECT_EQ(seen["intervals"]["31"], 4000);
  EXPECT_EQ(seen["intervals"]["105"], 20000);
  EXPECT_EQ(seen["intervals"]["331"], 20000);
  EXPECT_EQ(seen["intervals"]["245"], 200000);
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
  Flight f({"--key", "fpr test key", "--position"}, config);  // arming in POSCTL: signing is tested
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
  Flight f({"--position"}, config);  // arming in POSCTL: signing is tested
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

// What happened, not how much of it in a time window (a loaded machine
// delivers fewer frames): theirs were refused, ours never left (a udp://
// link answers no sender it has no valid frame of), nothing armed.
TEST(Px4Offboard, AWrongKeyIsRefusedBothWays) {
  Px4ClientConfig config;
  config.signing_key = TestKey();
  (*config.signing_key)[0] ^= 1;
  config.unix_minus_monotonic_ns = UnixMinusMonotonic();
  Flight f({"--key", "fpr test key", "--position"}, config);  // arming in POSCTL: signing is tested
  Px4Client& c = f.client();
  c.RequestArm(Now());
  f.RunUntil([&] { return c.arm_status().state != State::kPending && c.signing_counters()->bad_signature > 0; }, 10.0);
  EXPECT_EQ(c.arm_status().state, State::kTimedOut);
  EXPECT_FALSE(c.status().heard) << "its frames fail our check";
  EXPECT_GT(c.signing_counters()->bad_signature, 0);
  EXPECT_EQ(c.signing_counters()->accepted, 0);
  EXPECT_FALSE(f.link().has_peer()) << "no frame of it passed: it is no one's peer";
  EXPECT_GT(f.link().counters().writes_dropped, 0) << "the arm had nowhere to go";
  EXPECT_TRUE(f.peer_events().empty());
  const nlohmann::json seen = f.Report();
  EXPECT_EQ(seen["frames"], 0) << "nothing of ours reached it";
  EXPECT_EQ(seen["armed_ever"], false);
}

// Strangers on the autopilot's port while it flies, signed: random bytes, a
// replay of every signed datagram the autopilot sent (captured from the
// link), PX4 heartbeats forged unsigned and signed with a wrong key. None
// moves the peer: the autopilot gets every frame of ours, the strangers none,
// the arm is the operator's and taken.
TEST(Px4Offboard, StrangersOnTheSignedLinkNeverTakeItOver) {
  Px4ClientConfig config;
  config.signing_key = TestKey();
  config.unix_minus_monotonic_ns = UnixMinusMonotonic();
  Flight f({"--key", "fpr test key", "--position"}, config);  // arming in POSCTL: signing is tested
  Px4Client& c = f.client();
  ASSERT_TRUE(f.RunUntil([&] { return c.status().connected && f.captured().size() > 20; }, 10.0));
  ASSERT_EQ(f.peer_events().size(), 1u);
  const std::string peer = f.link().Describe();

  Stranger random_bytes(f.port()), replayer(f.port()), forger(f.port()), wrong_key(f.port());
  std::mt19937 rng(7);
  FrameWriter unsigned_writer(1, 1), wrong_writer(1, 1, [] {
    SigningKey k = TestKey();
    k[5] ^= 0x40;
    return k;
  }());
  std::size_t replayed = 0;
  std::vector<std::vector<std::uint8_t>> capture;
  c.RequestArm(Now());
  f.RunUntil([&] { return c.status().armed && replayed > 200; }, 15.0,
             [&](TimeNs) {
               for (int k = 0; k < 5; ++k) {
                 std::vector<std::uint8_t> junk(1 + rng() % 280);
                 for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
                 if (k == 0) junk[0] = 0xFD;  // a MAVLink 2 start now and then
                 random_bytes.Send(junk);
               }
               if (capture.size() < f.captured().size()) capture = f.captured();
               for (int k = 0; k < 5 && !capture.empty(); ++k, ++replayed)
                 replayer.Send(capture[replayed % capture.size()]);
               forger.Send(ForgedHeartbeat(unsigned_writer));
               wrong_key.Send(ForgedHeartbeat(wrong_writer));
             });
  EXPECT_TRUE(c.status().armed) << "the operator's arm, answered by the autopilot";
  EXPECT_GT(replayed, 200u);
  EXPECT_EQ(f.link().Describe(), peer) << "the peer never moved";
  EXPECT_EQ(f.link().counters().peer_changes, 1);
  EXPECT_EQ(f.peer_events().size(), 1u) << f.peer_events().back();
  EXPECT_EQ(random_bytes.Received(), 0);
  EXPECT_EQ(replayer.Received(), 0);
  EXPECT_EQ(forger.Received(), 0);
  EXPECT_EQ(wrong_key.Received(), 0);
  EXPECT_GT(c.signing_counters()->replayed + c.signing_counters()->stale, 0) << "the replays were seen and refused";
  EXPECT_GT(c.signing_counters()->unsigned_frames, 0);
  EXPECT_GT(c.signing_counters()->bad_signature, 0);
  const nlohmann::json seen = f.Report();
  EXPECT_EQ(seen["rejected_signature"], 0) << "the autopilot got only ours";
  EXPECT_EQ(seen["armed_ever"], true);
}

// Unsigned, a live autopilot is not displaced: a stranger's forged
// heartbeats are not even read while it speaks, and get nothing back; when
// it has been silent past the heartbeat timeout, a valid frame from another
// sender moves the peer, and that is logged.
TEST(Px4Offboard, UnsignedALiveAutopilotKeepsItsLink) {
  Px4ClientConfig config;
  Flight f({}, config);
  Px4Client& c = f.client();
  ASSERT_TRUE(f.RunUntil([&] { return c.status().connected; }, 10.0));
  const std::string peer = f.link().Describe();
  Stranger random_bytes(f.port()), forger(f.port());
  std::mt19937 rng(11);
  FrameWriter writer(1, 1);
  const long heartbeats_before = c.counters().heartbeats_in;
  f.RunUntil([&] { return forger.sent() > 100; }, 15.0,
             [&](TimeNs) {
               std::vector<std::uint8_t> junk(1 + rng() % 200);
               for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
               random_bytes.Send(junk);
               forger.Send(ForgedHeartbeat(writer));
             });
  EXPECT_GT(forger.sent(), 100);
  EXPECT_EQ(f.link().Describe(), peer);
  EXPECT_EQ(f.link().counters().peer_changes, 1);
  EXPECT_EQ(random_bytes.Received(), 0);
  EXPECT_EQ(forger.Received(), 0);
  EXPECT_FALSE(c.status().armed) << "no forged heartbeat was read";
  EXPECT_GE(f.link().counters().foreign_datagrams, 200);
  EXPECT_LT(c.counters().heartbeats_in - heartbeats_before, 30) << "only the autopilot's, at 1 Hz";
  // The autopilot gone (its stand-in stopped): the next valid sender after
  // the heartbeat timeout takes the link, logged.
  f.Report();
  ASSERT_TRUE(f.RunUntil([&] { return !c.status().connected; }, 5.0));
  f.RunUntil([&] { return f.link().counters().peer_changes > 1; }, 5.0,
             [&](TimeNs) { forger.Send(ForgedHeartbeat(writer)); });
  ASSERT_EQ(f.peer_events().size(), 2u);
  EXPECT_NE(f.peer_events()[1].find("peer moved from"), std::string::npos) << f.peer_events()[1];
  EXPECT_NE(f.peer_events()[1].find("silent for"), std::string::npos) << f.peer_events()[1];
}

}  // namespace
}  // namespace fpr::comms
