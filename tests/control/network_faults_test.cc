// The network faults on a transport's deliveries (what fpr-drone --faults
// does to its real sockets): latency and jitter, loss at its rate, the
// blackouts of everyone and a silent drone's, order kept, seeded; the
// faults file's network map parsed with its faults named.
#include "fpr/control/network_faults.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "../support/command.h"

namespace fpr::control {
namespace {

// A transport that hands over what a test put on it, at once.
struct Wire final : Transport {
  std::vector<InformationVector> zeta;
  std::vector<OperatorCommand> commands;
  void Publish(TimeNs, const InformationVector&) override {}
  void PublishOperator(TimeNs, const OperatorCommand&) override {}
  void DeliverUntil(TimeNs, const std::function<void(int, const InformationVector&)>& z,
                    const std::function<void(int, const OperatorCommand&)>& c) override {
    for (const InformationVector& v : zeta) z(0, v);
    for (const OperatorCommand& v : commands) c(0, v);
    zeta.clear();
    commands.clear();
  }
};

InformationVector ZetaFrom(int drone, TimeNs t) {
  InformationVector z;
  z.drone = drone;
  z.t_ns = t;
  return z;
}

constexpr TimeNs kMs = 1'000'000;

TEST(FaultyTransport, LatencyAndJitterDelayEachMessageAndKeepTheOrderWithoutJitter) {
  Wire wire;
  NetworkFaults f;
  f.latency_s = 0.030;
  FaultyTransport t(wire, f, 0, 1);
  std::vector<std::pair<TimeNs, TimeNs>> got;  // (sent, delivered)
  for (TimeNs now = 0; now <= 200 * kMs; now += kMs) {
    if (now % (20 * kMs) == 0) wire.zeta.push_back(ZetaFrom(1, now));
    t.DeliverUntil(
        now, [&](int, const InformationVector& z) { got.emplace_back(z.t_ns, now); },
        [](int, const OperatorCommand&) {});
  }
  ASSERT_EQ(got.size(), 9u) << "sent every 20 ms up to 170 ms; the later ones still on the way";
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].second - got[k].first, 30 * kMs);
    if (k > 0) {
      EXPECT_GT(got[k].first, got[k - 1].first);
    }
  }
  // With jitter: between the latency and the latency plus the jitter.
  f.jitter_s = 0.010;
  FaultyTransport j(wire, f, 0, 2);
  long n = 0;
  for (TimeNs now = 0; now <= 2000 * kMs; now += kMs) {
    wire.zeta.push_back(ZetaFrom(1, now));
    j.DeliverUntil(
        now,
        [&](int, const InformationVector& z) {
          ++n;
          EXPECT_GE(now - z.t_ns, 30 * kMs);
          EXPECT_LE(now - z.t_ns, 41 * kMs);  // the 1 ms step of this loop
        },
        [](int, const OperatorCommand&) {});
  }
  EXPECT_GT(n, 1900);
}

TEST(FaultyTransport, LossDropsAtItsRateAndTheSameSeedDropsTheSame) {
  Wire wire;
  NetworkFaults f;
  f.loss = 0.2;
  const auto run = [&](std::uint64_t seed) {
    FaultyTransport t(wire, f, 0, seed);
    std::vector<TimeNs> kept;
    for (TimeNs now = 0; now < 10000 * kMs; now += kMs) {
      wire.zeta.push_back(ZetaFrom(2, now));
      t.DeliverUntil(
          now, [&](int, const InformationVector& z) { kept.push_back(z.t_ns); }, [](int, const OperatorCommand&) {});
    }
    EXPECT_EQ(t.counters().lost + t.counters().passed, 10000);
    return kept;
  };
  const std::vector<TimeNs> a = run(7), b = run(7), c = run(8);
  // 8000 expected; 5 sigma of a binomial(10000, 0.8) is 200.
  EXPECT_NEAR(static_cast<double>(a.size()), 8000.0, 200.0);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(FaultyTransport, ABlackoutStopsEveryoneASilentDroneOnlyItself) {
  Wire wire;
  NetworkFaults f;
  f.blackouts.push_back({1.0, 2.0, -1});  // everyone, the operator too
  f.blackouts.push_back({3.0, 4.0, 2});   // drone 2 silent
  const TimeNs t0 = 500 * kMs;            // the windows count from here
  FaultyTransport t(wire, f, t0, 1);
  std::vector<std::pair<int, double>> zeta;  // (sender, its time from t0)
  std::vector<double> commands;
  for (TimeNs now = t0; now < t0 + 5000 * kMs; now += 100 * kMs) {
    wire.zeta.push_back(ZetaFrom(1, now));
    wire.zeta.push_back(ZetaFrom(2, now));
    OperatorCommand c;
    c.t_ns = now;
    wire.commands.push_back(c);
    t.DeliverUntil(
        now, [&](int, const InformationVector& z) { zeta.emplace_back(z.drone, SecondsFromNs(z.t_ns - t0)); },
        [&](int, const OperatorCommand& c2) { commands.push_back(SecondsFromNs(c2.t_ns - t0)); });
  }
  for (const auto& [sender, s] : zeta) {
    EXPECT_FALSE(s >= 1.0 - 1e-9 && s < 2.0 - 1e-9) << "drone " << sender << " at " << s << " s, in the blackout";
    if (sender == 2) {
      EXPECT_FALSE(s >= 3.0 - 1e-9 && s < 4.0 - 1e-9) << "drone 2 silent at " << s;
    }
  }
  EXPECT_EQ(std::count_if(zeta.begin(), zeta.end(), [](const auto& z) { return z.first == 1; }), 40);
  EXPECT_EQ(std::count_if(zeta.begin(), zeta.end(), [](const auto& z) { return z.first == 2; }), 30);
  EXPECT_EQ(commands.size(), 40u) << "the operator's commands stop only in the blackout of everyone";
  EXPECT_EQ(t.counters().blacked, 10 + 10 + 10 + 10);
}

TEST(NetworkFaults, TheFilesNetworkMapIsParsedAndItsFaultsNamed) {
  const std::string path = test::FreshPath("faults.yaml");
  std::ofstream(path) << "network: {latency_s: 0.02, jitter_s: 0.005, loss: 0.1, blackouts: [{from_s: 1, to_s: 2}], "
                         "silent: [{drone: 1, from_s: 3, to_s: 4}]}\n";
  const NetworkFaults f = ParseNetworkFaults(ConfigNode::LoadFile(path).Child("network"), 3, 10);
  EXPECT_DOUBLE_EQ(f.latency_s, 0.02);
  EXPECT_DOUBLE_EQ(f.loss, 0.1);
  ASSERT_EQ(f.blackouts.size(), 2u);
  EXPECT_EQ(f.blackouts[0].drone, -1);
  EXPECT_EQ(f.blackouts[1].drone, 1);
  EXPECT_TRUE(f.any());
  EXPECT_FALSE(NetworkFaults{}.any());
  const auto refused = [&](const std::string& yaml, const std::string& needle) {
    std::ofstream(path) << yaml;
    test::ExpectConfigError([&] { ParseNetworkFaults(ConfigNode::LoadFile(path).Child("network"), 3, 10); }, needle);
  };
  refused("network: {silent: [{from_s: 1, to_s: 2}]}\n", "a silent peer needs its 'drone'");
  refused("network: {silent: [{drone: 3, from_s: 1, to_s: 2}]}\n", "drone");
  refused("network: {loss: 1.5}\n", "loss");
  refused("network: {blackouts: [{from_s: 2, to_s: 1}]}\n", "must be after from_s");
  refused("network: {delay: 1}\n", "delay");
}

}  // namespace
}  // namespace fpr::control
