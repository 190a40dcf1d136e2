// fpr-keys: the robot's DDS Security keys (docs/security.md). `init` makes
// a whole set (the identity and permissions CAs, the governance, and a
// certificate, key and permissions for each drone and the operator);
// `issue` one participant more from an existing set's CAs (a replacement
// drone); `revoke` puts a participant's certificate on the set's
// revocation list (a stolen drone or laptop); `show` what a set holds, when
// each certificate expires and which are revoked. For
// the autopilot link (MAVLink 2 signing): `mavlink-key` makes a 32-byte
// secret, `mavlink-setup` gives it to the autopilot with SETUP_SIGNING.
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/common/files.h"
#include "fpr/comms/dds_security.h"
#include "fpr/comms/link.h"
#include "fpr/comms/px4_client.h"
#include "fpr/io/clock.h"
#include "fpr/io/drone_config.h"

namespace {

namespace fs = std::filesystem;
using namespace fpr;

std::string Date(long long unix_s) {
  const std::time_t t = static_cast<std::time_t>(unix_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

int Show(const std::string& dir) {
  if (!fs::exists(fs::path(dir) / "identity_ca.pem")) {
    throw ConfigError(dir + ": no key set here (identity_ca.pem missing; fpr-keys init --out " + dir + ")");
  }
  const long long now = std::time(nullptr);
  int expired = 0;
  const std::vector<std::string> revoked = comms::RevokedSerials(dir);
  const auto line = [&](const std::string& what, const std::string& pem) {
    const comms::CertificateInfo c = comms::ReadCertificate(pem);
    const bool valid = c.not_before_unix <= now && now < c.not_after_unix;
    const bool is_revoked = std::find(revoked.begin(), revoked.end(), comms::CertificateSerial(pem)) != revoked.end();
    expired += valid ? 0 : 1;
    std::printf("%-16s %-40s until %s%s%s\n", what.c_str(), c.subject.c_str(), Date(c.not_after_unix).c_str(),
                valid ? "" : "  NOT VALID NOW", is_revoked ? "  REVOKED" : "");
  };
  line("identity CA", dir + "/identity_ca.pem");
  line("permissions CA", dir + "/permissions_ca.pem");
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_directory() && fs::exists(e.path() / "cert.pem")) {
      line(e.path().filename().string(), (e.path() / "cert.pem").string());
    }
  }
  return expired == 0 ? kExitOk : kExitPartial;
}

void WriteSecret(const std::string& path, const comms::SigningKey& key, bool force) {
  // Only a regular file is ever replaced (never /dev/null, a folder or a
  // link), and it is mode 0600 before the secret is in it.
  CheckReplaceable(path);
  if (PathExists(path) && !force) throw ConfigError(path + " exists: --force replaces it");
  WriteFileAtomically(path, std::string_view(reinterpret_cast<const char*>(key.data()), key.size()), 0600);
}

// SETUP_SIGNING to the autopilot on `url`, then a signed frame from it with
// the key: the proof it took the key.
int MavlinkSetup(const std::string& url, const std::string& key_file, int sysid, double timeout_s) {
  const comms::SigningKey key = io::LoadSigningKey(key_file);
  std::unique_ptr<comms::Link> link = comms::OpenLink(url);
  comms::Px4ClientConfig pc;
  pc.autopilot_sysid = static_cast<std::uint8_t>(sysid);
  pc.unix_minus_monotonic_ns = io::UnixMinusMonotonicNs();
  comms::Px4Client px4(pc, [&](std::span<const std::uint8_t> b) { link->Write(b); });
  std::array<std::uint8_t, 2048> buf{};
  const TimeNs until = io::MonotonicNs() + NsFromSeconds(timeout_s);
  bool sent = false;
  while (io::MonotonicNs() < until) {
    comms::PumpLink(*link, px4, buf, io::MonotonicNs(),
                    [](const std::string& line) { std::printf("fpr-keys: %s\n", line.c_str()); });
    px4.Tick(io::MonotonicNs());
    if (!sent && px4.status().heard) {
      px4.ProvisionSigning(io::MonotonicNs(), key);
      sent = true;
      std::printf("fpr-keys: SETUP_SIGNING sent to system %d on %s\n", sysid, link->Describe().c_str());
    }
    if (sent && px4.signing_counters()->accepted > 0) {
      std::printf(
          "fpr-keys: the autopilot signs with the key now (a frame of it checked): keep %s owner-only and "
          "set autopilot.signing_key in the drone's file\n",
          key_file.c_str());
      return kExitOk;
    }
    pollfd fds{link->fd(), POLLIN, 0};
    ::poll(&fds, 1, 10);
  }
  const std::string why = sent ? "no frame of the autopilot signed with the key: it did not take it (PX4 takes "
                                 "SETUP_SIGNING on a link its MAV_SIGN_CFG allows: USB by default)"
                               : "no heartbeat of system " + std::to_string(sysid) + " on " + url;
  std::fprintf(stderr, "fpr-keys: %s\n", why.c_str());
  return kExitPartial;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "fpr-keys: the robot's DDS Security keys (OpenSSL; Cyclone DDS's authentication, access control and "
      "encryption). docs/security.md."};
  app.require_subcommand(1);
  std::string out, keys, name;
  comms::KeySetConfig c;
  bool force = false;
  CLI::App* init = app.add_subcommand("init",
                                      "make a key set: both CAs, the governance, each drone's and the "
                                      "operator's certificate, key and permissions");
  init->add_option("--out", out,
                   "the folder (created); copy each participant's folder and the CA certificates "
                   "and governance to its machine, never the CA keys")
      ->required();
  init->add_option("--drones", c.drones, "drones in the robot")->check(CLI::Range(1, 32));
  init->add_option("--domain", c.domain, "the DDS domain they fly on")->check(CLI::Range(0, 232));
  init->add_option("--days", c.valid_days, "how long the certificates and permissions are valid")
      ->check(apps::Number(Range::Closed(1, 3650)));
  init->add_flag("--force", force, "replace a key set already in --out");
  CLI::App* issue = app.add_subcommand("issue", "one participant more from an existing set's CAs");
  int drone = -1;
  bool op = false;
  issue->add_option("--keys", keys, "the key set (fpr-keys init --out)")->required();
  issue->add_option("--name", name, "its name (its certificate's CN and its folder)")->required();
  issue->add_option("--drone", drone, "it flies as this drone (publishes that drone's topics)")
      ->check(CLI::Range(0, 31));
  issue->add_flag("--operator", op, "it is an operator (publishes the operator's topics)");
  issue->add_option("--domain", c.domain, "the DDS domain")->check(CLI::Range(0, 232));
  issue->add_option("--days", c.valid_days, "how long it is valid")->check(apps::Number(Range::Closed(1, 3650)));
  issue->add_flag("--force", force, "replace an existing identity of that name (only with its own topics)");
  CLI::App* revoke =
      app.add_subcommand("revoke",
                         "put a participant's certificate on the set's revocation list (identity_crl.pem; copy it to "
                         "every drone's keys folder)");
  revoke->add_option("--keys", keys, "the key set (fpr-keys init --out)")->required();
  revoke->add_option("--name", name, "the participant (drone1, operator, ...)")->required();
  CLI::App* show = app.add_subcommand("show", "what a key set holds, until when, and what is revoked");
  show->add_option("keys", keys, "the key set")->required();
  std::string key_file, url;
  int sysid = 1;
  double timeout_s = 10;
  CLI::App* mkey = app.add_subcommand("mavlink-key", "a MAVLink 2 signing key: 32 random bytes, owner-only");
  mkey->add_option("--out", key_file, "the key file")->required();
  mkey->add_flag("--force", force, "replace the file");
  CLI::App* msetup = app.add_subcommand(
      "mavlink-setup", "give the autopilot a signing key with SETUP_SIGNING, over a link trusted now (USB, a cable)");
  msetup->add_option("--url", url, "the autopilot's link, as in the drone file (serial:///dev/ttyACM0:57600, ...)")
      ->required();
  msetup->add_option("--key", key_file, "the key file (fpr-keys mavlink-key)")->required();
  msetup->add_option("--sysid", sysid, "the autopilot's MAV_SYS_ID")->check(CLI::Range(1, 255));
  msetup->add_option("--timeout", timeout_s, "seconds to wait for the autopilot")
      ->check(apps::Number(Range::Closed(1, 120)));
  FPR_PARSE(app, argc, argv);
  try {
    if (init->parsed()) {
      comms::MakeKeySet(out, c, force);
      std::printf("fpr-keys: %d drones and the operator on domain %d, valid %.0f days, in %s\n", c.drones, c.domain,
                  c.valid_days, out.c_str());
      return Show(out);
    }
    if (issue->parsed()) {
      if ((drone >= 0) == op) throw ConfigError("fpr-keys issue: give exactly one of --drone I and --operator");
      comms::IssueParticipant(keys, name, c.domain, op ? comms::OperatorPublishes() : comms::DronePublishes(drone),
                              c.valid_days, 0, force);
      std::printf("fpr-keys: %s issued in %s/%s\n", name.c_str(), keys.c_str(), name.c_str());
      return kExitOk;
    }
    if (revoke->parsed()) {
      const std::string serial = comms::RevokeParticipant(keys, name);
      std::printf(
          "fpr-keys: %s (serial %s) revoked in %s/identity_crl.pem: copy it to every drone's and the "
          "operator's keys folder\n",
          name.c_str(), serial.c_str(), keys.c_str());
      return Show(keys);
    }
    if (mkey->parsed()) {
      WriteSecret(key_file, comms::NewSigningKey(), force);
      std::printf("fpr-keys: a signing key in %s (owner-only)\n", key_file.c_str());
      return kExitOk;
    }
    if (msetup->parsed()) return MavlinkSetup(url, key_file, sysid, timeout_s);
    return Show(keys);
  } catch (const std::exception& e) {
    return apps::Fail("fpr-keys", e);
  }
}
