// DDS Security on the robot's domain, with a key set made by MakeKeySet
// (what fpr-keys writes) and Cyclone's own plugins doing the checking: the
// robot's participants talk; one without a certificate sees nothing and
// injects nothing; drone 1's certificate cannot write drone 2's zeta or the
// operator's command; an expired certificate cannot join.
#include "fpr/comms/dds_security.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string_view>
#include <thread>

#include "../support/command.h"
#include "fpr/common/config.h"
#include "fpr/comms/dds.h"
#include "fpr/io/clock.h"
#include "fpr/io/process.h"

namespace fpr::comms {
namespace {

namespace fs = std::filesystem;

int PinnedDomain() {
  ::setenv("CYCLONEDDS_URI", kLoopbackOnlyConfig, 1);
  return 10 + ::getpid() % 200;
}

// One key set for the whole test program (EC keys are quick; the
// handshakes are what take time).
const std::string& Keys() {
  static const std::string dir = [] {
    const std::string d = "/tmp/" + std::to_string(::getpid()) + "_dds_keys";
    fs::remove_all(d);
    KeySetConfig c;
    c.drones = 3;
    c.domain = PinnedDomain();
    MakeKeySet(d, c, false);
    IssueParticipant(d, "expired", c.domain, DronePublishes(1), 1.0, -10.0);
    return d;
  }();
  return dir;
}

bool Spin(const std::function<bool()>& done, double timeout_s) {
  const TimeNs end = io::MonotonicNs() + NsFromSeconds(timeout_s);
  while (io::MonotonicNs() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

DdsTransportConfig Drone(int self) {
  DdsTransportConfig c;
  c.drones = 3;
  c.self = self;
  return c;
}

control::InformationVector Zeta(int drone, double theta) {
  control::InformationVector z;
  z.drone = drone;
  z.theta = theta;
  return z;
}

TEST(DdsSecurity, AKeySetHasEveryFileAndKeepsItsKeysPrivate) {
  const std::string& d = Keys();
  for (const char* f : {"identity_ca.pem", "permissions_ca.pem", "governance.p7s", "drone0/cert.pem",
                        "drone2/permissions.p7s", "operator/key.pem"}) {
    EXPECT_TRUE(fs::exists(d + "/" + f)) << f;
  }
  for (const char* f : {"identity_ca.key", "permissions_ca.key", "drone1/key.pem", "operator/key.pem"}) {
    struct stat st {};
    ASSERT_EQ(::stat((d + "/" + f).c_str(), &st), 0) << f;
    EXPECT_EQ(st.st_mode & 0777, 0600u) << f << " must be owner-only";
  }
  const CertificateInfo c = ReadCertificate(d + "/drone1/cert.pem");
  EXPECT_NE(c.subject.find("CN=drone1"), std::string::npos) << c.subject;
  const long long now = std::time(nullptr);
  EXPECT_LE(c.not_before_unix, now);
  EXPECT_NEAR(static_cast<double>(c.not_after_unix - now), 365 * 86400.0, 120.0) << "a year, as asked";
  // Permissions: drone 1 publishes its own topics only.
  std::ifstream in(d + "/drone1/permissions.xml");
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(xml.find("<topic>rt/fpr/drone1/zeta</topic>"), std::string::npos);
  EXPECT_EQ(xml.find("rt/fpr/drone2/zeta"), std::string::npos);
  EXPECT_EQ(xml.find("rt/fpr/operator/command"), std::string::npos);
  EXPECT_THROW(MakeKeySet(d, KeySetConfig{}, false), ConfigError) << "an existing set is not overwritten";
  EXPECT_THROW(SecurityFilesIn(d, "drone7"), ConfigError);
}

TEST(DdsSecurity, TheRobotTalksAndAParticipantWithoutCertificateHearsAndInjectsNothing) {
  const int domain = PinnedDomain();
  const DdsSecurityFiles f0 = SecurityFilesIn(Keys(), "drone0");
  DdsParticipant p0(domain, &f0);
  EXPECT_TRUE(p0.secure());
  DdsTransport drone0(p0, Drone(0));
  // Drone 1 with its certificate, and the intruder without one, each in its
  // own process; the intruder writes drone 1's zeta and the operator's land
  // and listens, for 8 s.
  const std::string out1 = test::FreshPath("dds_drone1.out"), out = test::FreshPath("dds_intruder.out");
  io::ChildProcess drone1 =
      io::ChildProcess::Start({FPR_DDS_INTRUDER, std::to_string(domain), "8", Keys(), "drone1"}, {out1, out1});
  io::ChildProcess intruder = io::ChildProcess::Start({FPR_DDS_INTRUDER, std::to_string(domain), "8"}, {out, out});
  int from_drone1 = 0, injected = 0, actions = 0;
  const auto step = [&] {
    drone0.Publish(io::MonotonicNs(), Zeta(0, 0.5));
    drone0.DeliverUntil(
        io::MonotonicNs(),
        [&](int, const control::InformationVector& z) {
          if (z.theta == 1.0) ++from_drone1;
          if (z.theta == 666.0) ++injected;
        },
        [](int, const control::OperatorCommand&) {});
    drone0.TakeActions(io::MonotonicNs(), [&](const OperatorActionMessage&) { ++actions; });
  };
  // The authenticated pair finds each other (the handshake takes a moment).
  ASSERT_TRUE(Spin(
      [&] {
        step();
        return from_drone1 > 5;
      },
      20.0))
      << "drone 0 and drone 1, both with the set's certificates, never heard each other";
  // Then traffic both ways while the intruder runs.
  Spin(
      [&] {
        step();
        return intruder.Wait(0.0).has_value();
      },
      20.0);
  const auto status = intruder.Wait(10.0);
  ASSERT_TRUE(status && status->Ok()) << test::ReadTextFile(out);
  const auto status1 = drone1.Wait(10.0);
  ASSERT_TRUE(status1 && status1->Ok()) << test::ReadTextFile(out1);
  EXPECT_GT(from_drone1, 100);
  EXPECT_EQ(test::ReadTextFile(out1).find("heard=0 "), std::string::npos)
      << "drone 1 with its certificate heard drone 0: " << test::ReadTextFile(out1);
  EXPECT_EQ(injected, 0) << "a participant without a certificate reached drone 0";
  EXPECT_EQ(actions, 0) << "an operator's command without a certificate reached drone 0";
  EXPECT_NE(test::ReadTextFile(out).find("heard=0 matched=0"), std::string::npos)
      << "the intruder heard the robot, or discovered it: " << test::ReadTextFile(out);
}

// A stolen drone: drone 1's certificate revoked (fpr-keys revoke). Drone 0,
// given the set's new revocation list, refuses it at the handshake, though
// the thief's copy of the files, taken before, has no list; a spare
// certificate for drone 1, not revoked, still talks to drone 0 (the list
// refuses only what is on it, and the test can fail).
TEST(DdsSecurity, ARevokedCertificateIsRefusedAndTheOthersStillTalk) {
  const int domain = PinnedDomain();
  const std::string keys = "/tmp/" + std::to_string(::getpid()) + "_dds_keys_revoke", stolen = keys + "_stolen";
  fs::remove_all(keys);
  fs::remove_all(stolen);
  KeySetConfig c;
  c.drones = 3;
  c.domain = domain;
  c.extra = {"drone1-spare"};
  c.extra_as_drone = 1;
  MakeKeySet(keys, c, false);
  EXPECT_TRUE(RevokedSerials(keys).empty());
  EXPECT_TRUE(SecurityFilesIn(keys, "drone0").crl.empty()) << "no list before a revocation";
  fs::copy(keys, stolen, fs::copy_options::recursive);
  const std::string serial = RevokeParticipant(keys, "drone1");
  EXPECT_EQ(CertificateSerial(keys + "/drone1/cert.pem"), serial);
  EXPECT_EQ(RevokedSerials(keys), std::vector<std::string>{serial});
  EXPECT_EQ(RevokeParticipant(keys, "drone1"), serial);
  EXPECT_EQ(RevokedSerials(keys).size(), 1u) << "revoking again changes nothing";
  EXPECT_NE(CertificateSerial(keys + "/drone1-spare/cert.pem"), serial);
  const DdsSecurityFiles f0 = SecurityFilesIn(keys, "drone0");
  ASSERT_FALSE(f0.crl.empty());
  DdsParticipant p0(domain, &f0);
  DdsTransport drone0(p0, Drone(0));
  int from_drone1 = 0;
  const auto step = [&] {
    drone0.Publish(io::MonotonicNs(), Zeta(0, 0.5));
    drone0.DeliverUntil(
        io::MonotonicNs(), [&](int, const control::InformationVector& z) { from_drone1 += z.theta == 1.0 ? 1 : 0; },
        [](int, const control::OperatorCommand&) {});
  };
  const std::string out = test::FreshPath("dds_revoked.out"), out_spare = test::FreshPath("dds_spare.out");
  io::ChildProcess thief =
      io::ChildProcess::Start({FPR_DDS_INTRUDER, std::to_string(domain), "8", stolen, "drone1"}, {out, out});
  Spin(
      [&] {
        step();
        return thief.Wait(0.0).has_value();
      },
      20.0);
  const auto status = thief.Wait(10.0);
  ASSERT_TRUE(status && status->Ok()) << test::ReadTextFile(out);
  EXPECT_EQ(from_drone1, 0) << "drone 0 took the revoked drone 1's zeta";
  EXPECT_NE(test::ReadTextFile(out).find("heard=0 matched=0"), std::string::npos)
      << "the revoked drone heard the robot: " << test::ReadTextFile(out);
  io::ChildProcess spare = io::ChildProcess::Start(
      {FPR_DDS_INTRUDER, std::to_string(domain), "8", keys, "drone1-spare"}, {out_spare, out_spare});
  EXPECT_TRUE(Spin(
      [&] {
        step();
        return from_drone1 > 5;
      },
      20.0))
      << "the spare certificate never got through: " << test::ReadTextFile(out_spare);
  Spin(
      [&] {
        step();
        return spare.Wait(0.0).has_value();
      },
      20.0);
  const auto status_spare = spare.Wait(10.0);
  ASSERT_TRUE(status_spare && status_spare->Ok()) << test::ReadTextFile(out_spare);
  EXPECT_EQ(test::ReadTextFile(out_spare).find("heard=0 "), std::string::npos) << test::ReadTextFile(out_spare);
  fs::remove_all(keys);
  fs::remove_all(stolen);
}

// The same intruder against an unsecured robot hears and injects: the test
// above could fail.
TEST(DdsSecurity, WithoutSecurityTheSameIntruderGetsThrough) {
  const int domain = PinnedDomain() + 1;
  DdsParticipant p0(domain);
  DdsTransport drone0(p0, Drone(0));
  const std::string out = test::FreshPath("dds_intruder_open.out");
  io::ChildProcess intruder = io::ChildProcess::Start({FPR_DDS_INTRUDER, std::to_string(domain), "3"}, {out, out});
  int injected = 0, actions = 0;
  Spin(
      [&] {
        drone0.Publish(io::MonotonicNs(), Zeta(0, 0.5));
        drone0.DeliverUntil(
            io::MonotonicNs(), [&](int, const control::InformationVector& z) { injected += z.theta == 666.0 ? 1 : 0; },
            [](int, const control::OperatorCommand&) {});
        drone0.TakeActions(io::MonotonicNs(), [&](const OperatorActionMessage&) { ++actions; });
        return intruder.Wait(0.0).has_value();
      },
      20.0);
  intruder.Wait(10.0);
  EXPECT_GT(injected, 10);
  EXPECT_GT(actions, 10);
  EXPECT_EQ(test::ReadTextFile(out).find("heard=0 "), std::string::npos) << test::ReadTextFile(out);
}

// Everything drone 0 sends while a peer reads it, as captured on the
// loopback interface (AF_PACKET: root only); whether `marker` appears in it.
bool MarkerOnTheWire(int domain, const DdsSecurityFiles* files, const std::string& marker) {
  const int sock = ::socket(AF_PACKET, SOCK_RAW, htons(ETH_P_ALL));
  if (sock < 0) {
    ADD_FAILURE() << "AF_PACKET socket: " << std::strerror(errno);
    return false;
  }
  sockaddr_ll at{};
  at.sll_family = AF_PACKET;
  at.sll_protocol = htons(ETH_P_ALL);
  at.sll_ifindex = static_cast<int>(::if_nametoindex("lo"));
  EXPECT_EQ(::bind(sock, reinterpret_cast<sockaddr*>(&at), sizeof at), 0) << std::strerror(errno);
  // Other tests may be flooding lo (ctest runs two at once: camera frames in
  // SITL): a deep buffer, and the capture drained in short turns so that the
  // status keeps being published.
  const timeval tv{0, 2'000};
  ::setsockopt(sock, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const int depth = 16 << 20;
  ::setsockopt(sock, SOL_SOCKET, SO_RCVBUF, &depth, sizeof depth);
  DdsParticipant p(domain, files);
  DdsTransport drone0(p, Drone(0));
  const std::string out = test::FreshPath("dds_wire_peer.out");
  std::vector<std::string> argv = {FPR_DDS_INTRUDER, std::to_string(domain), "4"};
  if (files != nullptr) argv.insert(argv.end(), {Keys(), "drone1"});
  io::ChildProcess peer = io::ChildProcess::Start(argv, {out, out});
  std::string captured;
  std::size_t total = 0;
  std::vector<char> buf(70000);
  DroneStatusMessage st;
  st.drone = 0;
  st.last_reason = marker;
  Spin(
      [&] {
        drone0.PublishStatus(st);
        const TimeNs turn = io::MonotonicNs() + 5'000'000;
        for (ssize_t got; io::MonotonicNs() < turn && (got = ::recv(sock, buf.data(), buf.size(), 0)) > 0;) {
          // Only what carries the marker's first bytes is kept: a busy lo
          // would otherwise fill the memory.
          const std::string_view pkt(buf.data(), static_cast<std::size_t>(got));
          total += pkt.size();
          if (pkt.find(marker.substr(0, 8)) != std::string_view::npos) captured.append(pkt);
        }
        return peer.Wait(0.0).has_value();
      },
      20.0);
  ::close(sock);
  EXPECT_GT(total, 10000u) << "the capture saw the traffic";
  return captured.find(marker) != std::string::npos;
}

// The payload on the wire is encrypted: a status's text, in the clear
// without security, is nowhere in the captured bytes with it.
TEST(DdsSecurity, OnTheWireTheDataIsEncrypted) {
  if (::geteuid() != 0) GTEST_SKIP() << "capturing the loopback interface (AF_PACKET) needs root";
  const std::string marker = "fpr-plaintext-marker-7f3a9c";
  EXPECT_TRUE(MarkerOnTheWire(PinnedDomain() + 2, nullptr, marker)) << "without security the text is in the clear";
  const DdsSecurityFiles f0 = SecurityFilesIn(Keys(), "drone0");
  EXPECT_FALSE(MarkerOnTheWire(PinnedDomain(), &f0, marker)) << "with DDS Security the text is on the wire";
}

TEST(DdsSecurity, ADronesCertificateCannotWriteAnotherDronesZetaNorTheOperatorsCommand) {
  const int domain = PinnedDomain();
  const DdsSecurityFiles f1 = SecurityFilesIn(Keys(), "drone1");
  DdsParticipant p1(domain, &f1);
  EXPECT_NO_THROW(DdsTransport(p1, Drone(1)));  // its own topics
  try {
    DdsTransport as_drone2(p1, Drone(2));
    ADD_FAILURE() << "drone 1's permissions let it write drone 2's zeta";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("writer"), std::string::npos) << e.what();
  }
  EXPECT_THROW(DdsTransport(p1, Drone(DdsTransport::kOperator)), ConfigError) << "nor the operator's topics";
}

// Said at start: a certificate near its end, past it, or not yet valid.
TEST(DdsSecurity, TheProgramsWarnOfACertificateNearItsEnd) {
  const long long now = std::time(nullptr);
  const CertificateInfo year = ReadCertificate(Keys() + "/drone0/cert.pem");
  EXPECT_EQ(CertificateWarning(year, now), "") << "a year left";
  const std::string soon = CertificateWarning(year, year.not_after_unix - 3 * 86400);
  EXPECT_NE(soon.find("expires in 3 days"), std::string::npos) << soon;
  const CertificateInfo old = ReadCertificate(Keys() + "/expired/cert.pem");
  const std::string gone = CertificateWarning(old, now);
  EXPECT_NE(gone.find("expired"), std::string::npos) << gone;
  EXPECT_NE(gone.find("CN=expired"), std::string::npos) << gone;
  EXPECT_NE(CertificateWarning(year, year.not_before_unix - 60).find("not valid before"), std::string::npos);
}

TEST(DdsSecurity, AnExpiredCertificateCannotJoin) {
  const int domain = PinnedDomain();
  const CertificateInfo c = ReadCertificate(Keys() + "/expired/cert.pem");
  ASSERT_LT(c.not_after_unix, std::time(nullptr)) << "the test's certificate has expired";
  DdsSecurityFiles f = SecurityFilesIn(Keys(), "drone1");
  EXPECT_NO_THROW(DdsParticipant(domain, &f)) << "the same set's valid certificate joins";
  f.certificate = Keys() + "/expired/cert.pem";
  f.private_key = Keys() + "/expired/key.pem";
  f.permissions = Keys() + "/expired/permissions.p7s";
  try {
    DdsParticipant p(domain, &f);
    ADD_FAILURE() << "Cyclone let an expired certificate join";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(f.certificate), std::string::npos) << "names the certificate: " << e.what();
  }
}

}  // namespace
}  // namespace fpr::comms
