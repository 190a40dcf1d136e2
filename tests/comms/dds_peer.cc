// The other process of the DDS tests: drone 1 of an n-drone robot on the
// given domain. It answers each zeta of drone 0 with its own (theta + 1000,
// the rest echoed) and reports what reached it from the operator in its
// status at 20 Hz: "refs=R q0=X actions=SEQ:ACTION,... dropped=D".
//   fpr_test_dds_peer DOMAIN N SECONDS
#include <chrono>
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>

#include "fpr/comms/dds.h"
#include "fpr/io/clock.h"

namespace {
volatile std::sig_atomic_t stop = 0;
fpr::TimeNs Now() { return fpr::io::MonotonicNs(); }
}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s DOMAIN N SECONDS\n", argv[0]);
    return 2;
  }
  std::signal(SIGTERM, [](int) { stop = 1; });
  fpr::comms::DdsParticipant participant(std::stoi(argv[1]));
  fpr::comms::DdsTransportConfig config;
  config.drones = std::stoi(argv[2]);
  config.self = 1;
  config.unix_minus_monotonic_ns = fpr::io::UnixMinusMonotonicNs();
  fpr::comms::DdsTransport transport(participant, config);
  const fpr::TimeNs end = Now() + static_cast<fpr::TimeNs>(std::stod(argv[3]) * 1e9);
  long refs = 0;
  double q0 = 0;
  std::string actions;
  fpr::TimeNs last_status = 0;
  while (!stop && Now() < end) {
    transport.DeliverUntil(
        Now(),
        [&](int, const fpr::control::InformationVector& z) {
          if (z.drone != 0) return;
          fpr::control::InformationVector mine = z;
          mine.drone = 1;
          mine.theta = z.theta + 1000;
          mine.t_ns = Now();
          transport.Publish(mine.t_ns, mine);
        },
        [&](int, const fpr::control::OperatorCommand& c) {
          ++refs;
          q0 = c.reference.q_d[0];
        });
    transport.TakeActions(Now(), [&](const fpr::comms::OperatorActionMessage& a) {
      actions += (actions.empty() ? "" : ",") + std::to_string(a.seq) + ":" + fpr::control::ToString(a.action);
    });
    if (Now() - last_status > 50'000'000) {
      fpr::comms::DroneStatusMessage s;
      s.t_ns = last_status = Now();
      s.drone = 1;
      s.state_name = "peer";
      s.last_reason = "refs=" + std::to_string(refs) + " q0=" + std::to_string(q0) + " actions=" + actions +
                      " dropped=" + std::to_string(transport.counters().dropped);
      transport.PublishStatus(s);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return 0;
}
