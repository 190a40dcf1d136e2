// zeta between two processes over Cyclone DDS on loopback (target: one way
// <= 200 us), against Cyclone's own ddsperf in the same run, both as a ping
// answered by a pong at 50 Hz (the control rate), both reporting the round
// trip's median: the ratio does not depend on how either halves it.
//   fpr-bench-dds                 the benchmarks (CYCLONEDDS_URI pinned to lo unless set)
//   fpr-bench-dds --pong DOMAIN [KEYS]   the other process (started by the benchmark)
// The round trip also with DDS Security (a key set made as fpr-keys makes
// it; discovery, liveliness, messages and data encrypted): its cost against
// the unsecured transport in the same run.
#include <benchmark/benchmark.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <optional>

#include "fpr/comms/dds.h"
#include "fpr/comms/dds_security.h"
#include "fpr/io/clock.h"
#include "fpr/io/process.h"

namespace {

using namespace fpr;

fpr::TimeNs Now() { return fpr::io::MonotonicNs(); }

int Domain() { return 150 + ::getpid() % 50; }

// A key set for the secured round trip, made once.
const std::string& Keys() {
  static const std::string dir = [] {
    const std::string d = "/tmp/fpr_bench_dds_keys_" + std::to_string(::getpid());
    comms::KeySetConfig c;
    c.domain = Domain() + 1;
    comms::MakeKeySet(d, c, true);
    return d;
  }();
  return dir;
}

// Drone 1: each zeta of drone 0 answered at once with its own.
int Pong(int domain, const std::string& keys) {
  std::optional<comms::DdsSecurityFiles> f;
  if (!keys.empty()) f = comms::SecurityFilesIn(keys, "drone1");
  comms::DdsParticipant p(domain, f ? &*f : nullptr);
  comms::DdsTransportConfig c;
  c.self = 1;
  comms::DdsTransport t(p, c);
  const TimeNs end = Now() + 120 * kNsPerSecond;
  while (Now() < end && ::getppid() != 1) {
    t.DeliverUntil(
        Now(),
        [&](int, const control::InformationVector& z) {
          if (z.drone != 0) return;
          control::InformationVector mine = z;
          mine.drone = 1;
          t.Publish(z.t_ns, mine);
        },
        [](int, const control::OperatorCommand&) {});
    t.WaitForZeta(100'000'000);
  }
  return 0;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Round trips at 50 Hz, the answer taken as soon as it is there (both ends
// wait on a DDS waitset, as ddsperf does).
// state.range(0): 1 with DDS Security (its own domain: Cyclone secures a
// domain per process).
void BM_ZetaRoundTripBetweenProcesses(benchmark::State& state) {
  const bool secure = state.range(0) == 1;
  const int domain = Domain() + (secure ? 1 : 0);
  std::vector<std::string> argv = {"/proc/self/exe", "--pong", std::to_string(domain)};
  std::optional<comms::DdsSecurityFiles> f;
  if (secure) {
    argv.push_back(Keys());
    f = comms::SecurityFilesIn(Keys(), "drone0");
  }
  io::ChildProcess pong = io::ChildProcess::Start(argv);
  comms::DdsParticipant p(domain, f ? &*f : nullptr);
  comms::DdsTransportConfig c;
  c.self = 0;
  comms::DdsTransport t(p, c);
  for (TimeNs until = Now() + 20 * kNsPerSecond; t.MatchedZetaPublishers() < 1 && Now() < until;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // both ends matched
  std::vector<double> rtt_us;
  long lost = 0;
  double theta = 0;
  for (auto _ : state) {
    control::InformationVector z;
    z.drone = 0;
    z.theta = ++theta;
    const TimeNs sent = Now();
    z.t_ns = sent;
    t.Publish(sent, z);
    bool back = false;
    while (!back && Now() - sent < 100'000'000) {
      t.DeliverUntil(
          Now(), [&](int, const control::InformationVector& r) { back = back || r.theta == theta; },
          [](int, const control::OperatorCommand&) {});
      if (!back) t.WaitForZeta(100'000'000 - (Now() - sent));
    }
    const TimeNs received = Now();
    if (back) {
      rtt_us.push_back(1e-3 * static_cast<double>(received - sent));
      state.SetIterationTime(1e-9 * static_cast<double>(received - sent) / 2);
    } else {
      ++lost;
      state.SetIterationTime(0.1);
    }
    std::this_thread::sleep_until(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(sent + 20'000'000)));
  }
  state.counters["rtt_p50_us"] = Median(rtt_us);
  state.counters["one_way_p50_us"] = Median(rtt_us) / 2;
  state.counters["lost"] = static_cast<double>(lost);
  pong.Signal(SIGTERM);
  pong.Wait(5.0);
}
BENCHMARK(BM_ZetaRoundTripBetweenProcesses)
    ->ArgName("secure")
    ->Arg(0)
    ->Arg(1)
    ->UseManualTime()
    ->Iterations(250)
    ->Unit(benchmark::kMicrosecond);

// Cyclone's ddsperf, ping at 50 Hz against its pong, 5 s: the median of its
// per-second medians ("50%").
void BM_DdsperfPingPongBaseline(benchmark::State& state) {
  std::vector<double> p50;
  for (auto _ : state) {
    const std::string out = "/tmp/fpr_bench_ddsperf_" + std::to_string(::getpid()) + ".out";
    io::ChildProcess pong = io::ChildProcess::Start({"ddsperf", "-D", "8", "-i", std::to_string(Domain()), "pong"},
                                                    {"/dev/null", "/dev/null"});
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const io::ExitStatus s =
        io::RunProcess({"ddsperf", "-D", "6", "-i", std::to_string(Domain()), "ping", "50Hz"}, {out, out}, 20.0);
    pong.Signal(SIGTERM);
    pong.Wait(5.0);
    std::ifstream in(out);
    for (std::string line; std::getline(in, line);) {
      const std::size_t k = line.find(" 50% ");
      if (k == std::string::npos || line.find("cnt") == std::string::npos) continue;
      p50.push_back(std::stod(line.substr(k + 5)));
    }
    if (!s.Ok() && p50.empty()) state.SkipWithError(("ddsperf: " + s.Describe()).c_str());
  }
  state.counters["ddsperf_rtt_p50_us"] = Median(p50);
}
BENCHMARK(BM_DdsperfPingPongBaseline)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

int main(int argc, char** argv) {
  if ((argc == 3 || argc == 4) && std::string(argv[1]) == "--pong") {
    return Pong(std::stoi(argv[2]), argc == 4 ? argv[3] : "");
  }
  ::setenv("CYCLONEDDS_URI", fpr::comms::kLoopbackOnlyConfig, 0);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
