// The simulator's network: latency and jitter, loss at its rate, blackouts,
// and the same deliveries for the same seed.
#include <gtest/gtest.h>

#include <vector>

#include "fpr/sim/message_bus.h"

namespace fpr::sim {
namespace {

struct Delivery {
  TimeNs at;
  int to, from;
  TimeNs stamp;
};

std::vector<Delivery> Deliveries(const BusConfig& config, std::uint64_t seed, int steps) {
  MessageBus bus(config, 3, seed);
  std::vector<Delivery> out;
  for (int k = 0; k < steps; ++k) {
    const TimeNs t = 20'000'000LL * k;
    bus.DeliverUntil(t, [&](int to, const control::InformationVector& z) { out.push_back({t, to, z.drone, z.t_ns}); });
    for (int d = 0; d < 3; ++d) {
      control::InformationVector z;
      z.drone = d;
      z.t_ns = t;
      bus.Publish(t, z);
    }
  }
  return out;
}

TEST(MessageBus, LatencyJitterLossAndBlackouts) {
  BusConfig c;
  c.latency_s = 0.04;
  c.jitter_s = 0.01;
  const std::vector<Delivery> d = Deliveries(c, 1, 500);
  ASSERT_FALSE(d.empty());
  for (const Delivery& e : d) {
    EXPECT_NE(e.to, e.from);
    const double age = SecondsFromNs(e.at - e.stamp);
    EXPECT_GE(age, 0.04 - 1e-9);
    EXPECT_LE(age, 0.04 + 0.01 + 0.02 + 1e-9);  // plus up to one 50 Hz step of waiting
  }
  // 20 % loss: about a fifth of the 2 x 3 x 500 deliveries.
  c.loss = 0.2;
  const std::vector<Delivery> lossy = Deliveries(c, 1, 500);
  EXPECT_NEAR(static_cast<double>(lossy.size()) / static_cast<double>(d.size()), 0.8, 0.03);
  // A blackout of drone 1 from 2 to 4 s: nothing from it stamped in there arrives.
  c.loss = 0;
  c.blackouts.push_back({2.0, 4.0, 1});
  for (const Delivery& e : Deliveries(c, 1, 500)) {
    const double t = SecondsFromNs(e.stamp);
    EXPECT_FALSE(e.from == 1 && t >= 2.0 && t < 4.0);
  }
  // Same seed, same deliveries; another seed, others.
  c.loss = 0.2;
  const auto a = Deliveries(c, 5, 200), b = Deliveries(c, 5, 200), other = Deliveries(c, 6, 200);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(a[k].at == b[k].at && a[k].to == b[k].to);
  EXPECT_NE(a.size() == other.size() && std::equal(a.begin(), a.end(), other.begin(),
                                                   [](const Delivery& x, const Delivery& y) {
                                                     return x.at == y.at && x.to == y.to && x.from == y.from;
                                                   }),
            true);
}

// A drone's end: only its own mail, in time order; the others' waits for them.
TEST(MessageBus, AnEndpointTakesOnlyItsDronesMail) {
  BusConfig c;
  c.latency_s = 0.01;
  MessageBus bus(c, 3, 1);
  control::InformationVector z;
  z.drone = 0;
  for (TimeNs t : {0LL, 5'000'000LL}) {
    z.t_ns = t;
    bus.endpoint(0).Publish(t, z);  // to drones 1 and 2
  }
  control::OperatorCommand cmd;
  bus.PublishOperator(0, cmd);  // to all three
  std::vector<std::pair<int, TimeNs>> got;
  int commands = 0;
  const auto take = [&](int drone, TimeNs t) {
    bus.endpoint(drone).DeliverUntil(
        t, [&](int to, const control::InformationVector& v) { got.emplace_back(to, v.t_ns); },
        [&](int to, const control::OperatorCommand&) { commands += to == drone; });
  };
  take(1, 12'000'000);  // the first zeta and the command are due, the second not yet
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], std::make_pair(1, TimeNs{0}));
  EXPECT_EQ(commands, 1);
  take(1, 20'000'000);
  take(2, 20'000'000);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got[1], std::make_pair(1, TimeNs{5'000'000}));
  EXPECT_EQ(got[2], std::make_pair(2, TimeNs{0}));
  EXPECT_EQ(got[3], std::make_pair(2, TimeNs{5'000'000}));
  EXPECT_EQ(commands, 2);
  take(0, 20'000'000);  // drone 0: the operator's command only
  EXPECT_EQ(got.size(), 4u);
  EXPECT_EQ(commands, 3);
  EXPECT_EQ(bus.delivered(), 7);
}

}  // namespace
}  // namespace fpr::sim
