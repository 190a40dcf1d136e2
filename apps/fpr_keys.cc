// fpr-keys: the robot's DDS Security keys (docs/security.md). `init` makes
// a whole set (the identity and permissions CAs, the governance, and a
// certificate, key and permissions for each drone and the operator);
// `issue` one participant more from an existing set's CAs (a replacement
// drone); `show` what a set holds and when each certificate expires.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <string>

#include "cli.h"
#include "exit_code.h"
#include "fpr/common/config.h"
#include "fpr/comms/dds_security.h"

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
  const auto line = [&](const std::string& what, const std::string& pem) {
    const comms::CertificateInfo c = comms::ReadCertificate(pem);
    const bool valid = c.not_before_unix <= now && now < c.not_after_unix;
    expired += valid ? 0 : 1;
    std::printf("%-16s %-40s until %s%s\n", what.c_str(), c.subject.c_str(), Date(c.not_after_unix).c_str(),
                valid ? "" : "  NOT VALID NOW");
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
  CLI::App* show = app.add_subcommand("show", "what a key set holds and until when");
  show->add_option("keys", keys, "the key set")->required();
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
                              c.valid_days, 0);
      std::printf("fpr-keys: %s issued in %s/%s\n", name.c_str(), keys.c_str(), name.c_str());
      return kExitOk;
    }
    return Show(keys);
  } catch (const std::exception& e) {
    return apps::Fail("fpr-keys", e);
  }
}
