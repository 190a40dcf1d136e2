#include "fpr/control/network_faults.h"

#include <algorithm>
#include <string>
#include <utility>

namespace fpr::control {

std::pair<double, double> Interval(const ConfigNode& e, double duration) {
  const double from = e.GetDouble("from_s", Range::NonNegative());
  const double to = e.GetDouble("to_s", Range::NonNegative());
  if (!(to > from)) e.Child("to_s").Fail("must be after from_s (" + std::to_string(from) + ")");
  if (from > duration) e.Child("from_s").Fail("is after the scenario's end (" + std::to_string(duration) + " s)");
  return {from, to};
}

namespace {

// Sorted by due time, stable: equal times keep their arrival order.
template <typename Queue, typename Item>
void InsertByDue(Queue& q, Item&& item) {
  auto it = q.end();
  while (it != q.begin() && std::prev(it)->due_ns > item.due_ns) --it;
  q.insert(it, std::forward<Item>(item));
}

}  // namespace

NetworkFaults ParseNetworkFaults(const ConfigNode& n, int drones, double duration) {
  NetworkFaults f;
  n.ExpectOnlyKeys({"latency_s", "jitter_s", "loss", "blackouts", "silent"});
  if (n.Has("latency_s")) f.latency_s = n.GetDouble("latency_s", Range::Closed(0, 5));
  if (n.Has("jitter_s")) f.jitter_s = n.GetDouble("jitter_s", Range::Closed(0, 5));
  if (n.Has("loss")) f.loss = n.GetDouble("loss", Range::Closed(0, 1));
  // blackouts: nothing gets through (zeta nor operator); silent: one drone publishes nothing.
  for (const std::string key : {"blackouts", "silent"}) {
    const auto b = n.OptionalChild(key);
    if (!b) continue;
    for (std::size_t k = 0; k < b->Size(); ++k) {
      const ConfigNode e = b->At(k);
      if (key == "silent") {
        e.ExpectOnlyKeys({"drone", "from_s", "to_s"});
      } else {
        e.ExpectOnlyKeys({"from_s", "to_s"});
      }
      NetworkFaults::Blackout w;
      if (key == "silent") {
        if (!e.Has("drone")) e.Fail("a silent peer needs its 'drone'");
        w.drone = static_cast<int>(e.GetInt("drone", -1, drones - 1));  // a whole drone (0.5 was one)
        if (w.drone < 0) e.Child("drone").Fail("must name one drone, 0.." + std::to_string(drones - 1));
      }
      std::tie(w.from_s, w.to_s) = Interval(e, duration);
      f.blackouts.push_back(w);
    }
  }
  return f;
}

FaultyTransport::FaultyTransport(Transport& inner, const NetworkFaults& faults, TimeNs t0_ns, std::uint64_t seed)
    : inner_(inner), faults_(faults), t0_ns_(t0_ns), rng_(seed) {}

bool FaultyTransport::Admit(TimeNs t_ns, int sender, TimeNs& due_ns) {
  const double s = SecondsFromNs(t_ns - t0_ns_);
  for (const NetworkFaults::Blackout& b : faults_.blackouts) {
    if (s >= b.from_s && s < b.to_s && (b.drone < 0 || b.drone == sender)) {
      ++counters_.blacked;
      return false;
    }
  }
  if (faults_.loss > 0 && unit_(rng_) < faults_.loss) {
    ++counters_.lost;
    return false;
  }
  const TimeNs delay = NsFromSeconds(faults_.latency_s + faults_.jitter_s * unit_(rng_));
  counters_.delayed_max_ns = std::max<long>(counters_.delayed_max_ns, delay);
  due_ns = t_ns + delay;
  ++counters_.passed;
  return true;
}

void FaultyTransport::DeliverUntil(TimeNs t_ns, const std::function<void(int, const InformationVector&)>& zeta,
                                   const std::function<void(int, const OperatorCommand&)>& command) {
  inner_.DeliverUntil(
      t_ns,
      [&](int to, const InformationVector& z) {
        TimeNs due = 0;
        if (Admit(t_ns, z.drone, due)) InsertByDue(zeta_, Zeta{due, to, z});
      },
      [&](int to, const OperatorCommand& c) {
        TimeNs due = 0;
        if (Admit(t_ns, -1, due)) InsertByDue(commands_, Command{due, to, c});
      });
  while (!zeta_.empty() && zeta_.front().due_ns <= t_ns) {
    zeta(zeta_.front().to, zeta_.front().z);
    zeta_.pop_front();
  }
  while (!commands_.empty() && commands_.front().due_ns <= t_ns) {
    command(commands_.front().to, commands_.front().c);
    commands_.pop_front();
  }
}

}  // namespace fpr::control
