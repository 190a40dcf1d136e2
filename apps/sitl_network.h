// fpr-sitl --netns: the drones and the operator as separate machines. Each
// program runs in its own Linux network namespace, joined to the world by a
// veth pair on one bridge, so that its DDS traffic and its autopilot's UDP
// cross a network (not loopback) as they cross a lab's Wi-Fi. Needs root
// (CAP_NET_ADMIN); everything made is removed when this object goes, also
// on an error. Built with iproute2's `ip` (Debian's iproute2), as an
// administrator would, rather than netlink by hand: these are a handful of
// calls at start-up, not a data path.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "fpr/common/config.h"
#include "fpr/io/process.h"

namespace fpr::apps {

class SitlNetwork {
 public:
  // `members` namespaces (drones 0..n-1, then the operator) on a /24 of
  // their own; the world on the bridge at .1.
  explicit SitlNetwork(int members) {
    if (::geteuid() != 0) {
      throw ConfigError("--netns makes network namespaces and a bridge: it needs root (CAP_NET_ADMIN)");
    }
    const int tag = static_cast<int>(::getpid() % 100000);
    prefix_ = "fpr" + std::to_string(tag);
    subnet_ = "10.233." + std::to_string(tag % 250) + ".";
    bridge_ = prefix_ + "br";
    try {
      Make(members);
    } catch (...) {
      Remove();  // what was made so far
      throw;
    }
  }
  ~SitlNetwork() { Remove(); }
  SitlNetwork(const SitlNetwork&) = delete;
  SitlNetwork& operator=(const SitlNetwork&) = delete;

  std::string Address(int member) const { return subnet_ + std::to_string(10 + member); }
  std::string WorldAddress() const { return subnet_ + "1"; }
  const std::string& bridge() const { return bridge_; }
  const std::string& Namespace(int member) const { return namespaces_.at(static_cast<std::size_t>(member)); }

  // Cyclone DDS pinned to one interface of this network: discovery by
  // multicast on it, as a lab's network does it.
  static std::string DdsConfig(const std::string& interface) {
    return "<General><Interfaces><NetworkInterface name=\"" + interface +
           "\"/></Interfaces><AllowMulticast>spdp</AllowMulticast></General>";
  }
  // argv run in member's namespace with its DDS configuration.
  std::vector<std::string> Prefix(int member) const {
    return {"ip", "netns", "exec", Namespace(member), "env", "CYCLONEDDS_URI=" + DdsConfig("eth0")};
  }

 private:
  void Make(int members) {
    Ip({"link", "add", bridge_, "type", "bridge"});
    made_bridge_ = true;
    Ip({"addr", "add", subnet_ + "1/24", "dev", bridge_});
    Ip({"link", "set", bridge_, "up"});
    for (int k = 0; k < members; ++k) {
      const std::string ns = prefix_ + "n" + std::to_string(k);
      const std::string outside = prefix_ + "v" + std::to_string(k), inside = "eth0";
      Ip({"netns", "add", ns});
      namespaces_.push_back(ns);
      Ip({"link", "add", outside, "type", "veth", "peer", "name", inside, "netns", ns});
      Ip({"link", "set", outside, "master", bridge_});
      Ip({"link", "set", outside, "up"});
      Ip({"-n", ns, "addr", "add", Address(k) + "/24", "dev", inside});
      Ip({"-n", ns, "link", "set", inside, "up"});
      Ip({"-n", ns, "link", "set", "lo", "up"});
      // SPDP's multicast leaves through the veth (no default route in a fresh namespace).
      Ip({"-n", ns, "route", "add", "224.0.0.0/4", "dev", inside});
    }
  }
  void Remove() {
    for (const std::string& ns : namespaces_) Ip({"netns", "del", ns}, false);  // takes its veth pair along
    namespaces_.clear();
    if (made_bridge_) Ip({"link", "del", bridge_}, false);
    made_bridge_ = false;
  }

  static void Ip(const std::vector<std::string>& args, bool check = true) {
    std::vector<std::string> argv = {"ip"};
    argv.insert(argv.end(), args.begin(), args.end());
    const io::ExitStatus s = io::RunProcess(argv, {"/dev/null", "/dev/null"}, 10.0);
    if (check && !s.Ok()) {
      std::string cmd;
      for (const std::string& a : argv) cmd += a + " ";
      throw ConfigError("--netns: '" + cmd + "' failed (" + s.Describe() + ")");
    }
  }

  std::string prefix_, subnet_, bridge_;
  bool made_bridge_ = false;
  std::vector<std::string> namespaces_;
};

}  // namespace fpr::apps
