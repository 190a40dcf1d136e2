// DDS Security on the robot's domain (OMG DDS Security 1.1, Cyclone DDS's
// built-in plugins: PKI-DH authentication, access control by signed
// permissions, AES-GCM cryptography). What a participant needs, and what a
// lab makes once with fpr-keys (docs/security.md):
//
//   KEYS/identity_ca.pem        the identity CA (signs each participant's certificate)
//   KEYS/identity_ca.key        its private key (owner-only; keep it off the robot)
//   KEYS/permissions_ca.pem     the permissions CA (signs governance and permissions)
//   KEYS/permissions_ca.key     its private key (owner-only)
//   KEYS/governance.p7s         the domain's rules, S/MIME signed: discovery, liveliness
//                               and data encrypted, unauthenticated participants refused
//   KEYS/<name>/cert.pem        drone<i> or operator: its identity, with expiry
//   KEYS/<name>/key.pem         its private key (owner-only)
//   KEYS/<name>/permissions.p7s what it may publish and read, S/MIME signed, with expiry
//
// Drone i may publish only rt/fpr/drone<i>/{zeta,status,pose}; the operator
// only rt/fpr/operator/*; every participant may read the robot's topics.
// The documents are written by hand (XML of a fixed shape), signed and
// certified with OpenSSL's libcrypto: neither Cyclone nor Debian ships a
// tool that makes them (the OMG examples are made with the openssl CLI).
#pragma once
#include <string>
#include <vector>

namespace fpr::comms {

// The files of one participant, as Cyclone's properties take them.
struct DdsSecurityFiles {
  std::string identity_ca;
  std::string certificate;
  std::string private_key;
  std::string permissions_ca;
  std::string governance;
  std::string permissions;
  // The identity CA's certificate revocation list (identity_crl.pem), when
  // the set has one: Cyclone then refuses a peer whose certificate is on it.
  std::string crl;
};

// The files of participant `name` (drone<i>, operator) in a keys folder;
// throws ConfigError naming the first one missing.
DdsSecurityFiles SecurityFilesIn(const std::string& keys_dir, const std::string& name);

struct KeySetConfig {
  int drones = 3;
  int domain = 0;              // the domain the governance and permissions cover
  double valid_days = 365;     // certificates and permissions
  double valid_from_days = 0;  // negative: already valid (tests of expiry)
  // Extra participants besides drone0.. and operator, with the drones'
  // permissions of drone `as_drone` (tests: a second identity for a drone).
  std::vector<std::string> extra;
  int extra_as_drone = 0;
};

// Makes a whole key set in `dir` (created; refuses one that already holds a
// set unless `force`): both CAs, the governance, and a certificate, key and
// permissions for drone0 .. drone<n-1> and operator. Private keys are
// written owner-only (0600).
void MakeKeySet(const std::string& dir, const KeySetConfig& config, bool force);

// Throws ConfigError unless `name` is a participant's name: 1 to 64 of
// [A-Za-z0-9_-], starting with a letter or a digit. It becomes a folder of
// the key set, a certificate's CN and a permissions grant: nothing in it may
// leave the set (../x, /abs), break the XML (<, &, ") or the subject
// (CN=admin,O=evil).
void CheckParticipantName(const std::string& name);

// Issues one more participant's certificate and permissions from an
// existing key set's CAs (a replacement drone, or a test's participant).
// `publish` lists the DDS topics it may write (rt/...). An identity that
// exists is replaced only with `replace`, and then only by one with the
// same topics (its own); a name droneK is drone K's and publishes only its
// topics, "operator" only the operator's. Throws ConfigError otherwise.
void IssueParticipant(const std::string& dir, const std::string& name, int domain,
                      const std::vector<std::string>& publish, double valid_days, double valid_from_days,
                      bool replace = false);

// Revokes participant `name`'s certificate (a stolen drone or laptop): its
// serial goes on the set's revocation list, identity_crl.pem, signed by the
// identity CA (made on the first revocation; valid as long as the CA).
// Every participant given the new list (copy it to each drone's keys
// folder) refuses that certificate at the handshake; the participant's own
// files stay. Returns its serial (hex); revoking it again changes nothing.
std::string RevokeParticipant(const std::string& dir, const std::string& name);
// The serials (hex) on the set's revocation list; empty without one.
std::vector<std::string> RevokedSerials(const std::string& dir);
// A certificate's serial (hex), as RevokedSerials lists it.
std::string CertificateSerial(const std::string& pem_file);

// The topics drone i may publish, and the operator's.
std::vector<std::string> DronePublishes(int drone);
std::vector<std::string> OperatorPublishes();

// When a certificate stops being valid (Unix seconds), and its subject.
struct CertificateInfo {
  std::string subject;
  long long not_before_unix = 0, not_after_unix = 0;
};
CertificateInfo ReadCertificate(const std::string& pem_file);

// What a program says at start of the certificate it joins with: empty when
// it is valid for more than `warn_days`; else that it expires (when), or
// that it is not valid now (then Cyclone will refuse it).
std::string CertificateWarning(const CertificateInfo& c, long long now_unix, double warn_days = 14);

}  // namespace fpr::comms
