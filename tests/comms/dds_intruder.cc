// The other processes of the DDS Security tests (Cyclone secures a domain
// per process, and takes one identity per process well: a drone is a
// process). Without KEYS, the intruder: a participant without a
// certificate; for SECONDS it writes drone 1's zeta (theta 666) and an
// operator's land command at 50 Hz. With KEYS and NAME, drone 1 with that
// identity of the key set, writing its zeta with theta 1. Either listens to
// the other drones' zeta and prints "heard=N matched=M" at the end (zeta
// received from them, their zeta writers matched).
//   fpr_test_dds_intruder DOMAIN SECONDS [KEYS NAME]
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include <optional>

#include "fpr/comms/dds.h"
#include "fpr/comms/dds_security.h"
#include "fpr/io/clock.h"

int main(int argc, char** argv) {
  if (argc != 3 && argc != 5) {
    std::fprintf(stderr, "usage: %s DOMAIN SECONDS [KEYS NAME]\n", argv[0]);
    return 2;
  }
  const bool secure = argc == 5;
  std::optional<fpr::comms::DdsSecurityFiles> files;
  if (secure) files = fpr::comms::SecurityFilesIn(argv[3], argv[4]);
  fpr::comms::DdsParticipant participant(std::stoi(argv[1]), files ? &*files : nullptr);
  fpr::comms::DdsTransportConfig as_drone;
  as_drone.drones = 3;
  as_drone.self = 1;
  fpr::comms::DdsTransport drone1(participant, as_drone);
  fpr::comms::DdsTransportConfig as_operator = as_drone;
  as_operator.self = fpr::comms::DdsTransport::kOperator;
  as_operator.watch_only = secure;  // drone 1's permissions let it write no operator topic
  fpr::comms::DdsTransport op(participant, as_operator);
  const fpr::TimeNs end = fpr::io::MonotonicNs() + static_cast<fpr::TimeNs>(std::stod(argv[2]) * 1e9);
  long heard = 0;
  std::uint32_t seq = 0;
  while (fpr::io::MonotonicNs() < end) {
    fpr::control::InformationVector z;
    z.drone = 1;
    z.theta = secure ? 1.0 : 666.0;
    drone1.Publish(fpr::io::MonotonicNs(), z);
    if (!secure) op.PublishAction({fpr::io::MonotonicNs(), ++seq, -1, fpr::control::OperatorAction::kLand});
    // Another drone's (its own drone 1 zeta reaches its operator's reader).
    const auto count = [&](int, const fpr::control::InformationVector& got) { heard += got.drone != 1 ? 1 : 0; };
    drone1.DeliverUntil(fpr::io::MonotonicNs(), count, [](int, const fpr::control::OperatorCommand&) {});
    op.DeliverUntil(fpr::io::MonotonicNs(), count, [](int, const fpr::control::OperatorCommand&) {});
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Drone 1's readers are drone 0's and drone 2's zeta: writers of others.
  std::printf("heard=%ld matched=%d\n", heard, drone1.MatchedZetaPublishers());
  return 0;
}
