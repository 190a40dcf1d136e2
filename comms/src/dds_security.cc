#include "fpr/comms/dds_security.h"

#include <algorithm>
#include <cstdlib>

#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/ec.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "fpr/common/config.h"
#include "fpr/common/error.h"
#include "fpr/common/files.h"

namespace fpr::comms {
namespace {

namespace fs = std::filesystem;

struct Free {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(BIO* p) const { BIO_free(p); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
  void operator()(X509_EXTENSION* p) const { X509_EXTENSION_free(p); }
  void operator()(X509_CRL* p) const { X509_CRL_free(p); }
  void operator()(ASN1_TIME* p) const { ASN1_TIME_free(p); }
  void operator()(BIGNUM* p) const { BN_free(p); }
};
template <typename T>
using Owned = std::unique_ptr<T, Free>;

[[noreturn]] void Fail(const std::string& what) {
  const unsigned long e = ERR_get_error();
  char buf[256] = "";
  if (e != 0) ERR_error_string_n(e, buf, sizeof buf);
  throw ConfigError("fpr-keys: " + what + (e != 0 ? std::string(" (OpenSSL: ") + buf + ")" : std::string()));
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw ConfigError(p.string() + ": cannot read");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Written whole (a regular file only, never through a link), with its
// permissions before its content: 0600 for a private key.
void Write(const fs::path& p, const std::string& text, bool secret) {
  WriteFileAtomically(p.string(), text, secret ? 0600 : 0644);
}

std::string BioText(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return std::string(data, static_cast<std::size_t>(n));
}

Owned<EVP_PKEY> NewKey() {
  // ECDSA on P-256 (prime256v1): one of the two key types Cyclone's PKI-DH
  // authentication takes (the other is RSA-2048), and the cheaper to sign.
  Owned<EVP_PKEY> key(EVP_EC_gen("P-256"));
  if (!key) Fail("cannot make an EC P-256 key");
  return key;
}

std::string KeyPem(EVP_PKEY* key) {
  Owned<BIO> b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_PrivateKey(b.get(), key, nullptr, nullptr, 0, nullptr, nullptr)) Fail("cannot write a key");
  return BioText(b.get());
}

std::string CertPem(X509* cert) {
  Owned<BIO> b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509(b.get(), cert)) Fail("cannot write a certificate");
  return BioText(b.get());
}

// A PEM file read with OpenSSL's reader for its kind.
template <typename T>
Owned<T> LoadPem(const fs::path& p, T* (*read)(BIO*, T**, pem_password_cb*, void*), const char* what) {
  const std::string text = Read(p);
  Owned<BIO> b(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  Owned<T> x(read(b.get(), nullptr, nullptr, nullptr));
  if (!x) Fail(p.string() + ": not a PEM " + what);
  return x;
}
Owned<X509> LoadCert(const fs::path& p) { return LoadPem<X509>(p, PEM_read_bio_X509, "certificate"); }
Owned<EVP_PKEY> LoadKey(const fs::path& p) { return LoadPem<EVP_PKEY>(p, PEM_read_bio_PrivateKey, "private key"); }
Owned<X509_CRL> LoadCrl(const fs::path& p) {
  return LoadPem<X509_CRL>(p, PEM_read_bio_X509_CRL, "certificate revocation list");
}

// The subject "CN=<cn>,O=fpr", as the permissions name it.
std::string SubjectOf(const std::string& cn) { return "CN=" + cn + ",O=fpr"; }

// A certificate for `cn` on `key`, issued by (issuer, issuer_key), or
// self-signed as a CA when issuer is null. Valid from `from_days` to
// from_days + days from now.
Owned<X509> MakeCert(const std::string& cn, EVP_PKEY* key, X509* issuer, EVP_PKEY* issuer_key, bool ca, double days,
                     double from_days, long serial) {
  Owned<X509> x(X509_new());
  if (!x) Fail("cannot make a certificate");
  X509_set_version(x.get(), 2);  // v3
  if (serial > 0) {
    ASN1_INTEGER_set(X509_get_serialNumber(x.get()), serial);
  } else {
    // 63 random bits: unique within a set without a register of issued
    // serials, which revocation (by serial) relies on.
    Owned<BIGNUM> bn(BN_new());
    if (!bn || !BN_rand(bn.get(), 63, BN_RAND_TOP_ANY, BN_RAND_BOTTOM_ANY) ||
        !BN_to_ASN1_INTEGER(bn.get(), X509_get_serialNumber(x.get()))) {
      Fail("cannot draw a serial number");
    }
  }
  X509_gmtime_adj(X509_getm_notBefore(x.get()), static_cast<long>(from_days * 86400.0));
  X509_gmtime_adj(X509_getm_notAfter(x.get()), static_cast<long>((from_days + days) * 86400.0));
  X509_set_pubkey(x.get(), key);
  X509_NAME* name = X509_get_subject_name(x.get());
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC, reinterpret_cast<const unsigned char*>("fpr"), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
  X509_set_issuer_name(x.get(), issuer != nullptr ? X509_get_subject_name(issuer) : name);
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer != nullptr ? issuer : x.get(), x.get(), nullptr, nullptr, 0);
  const auto add = [&](int nid, const char* value) {
    Owned<X509_EXTENSION> e(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value));
    if (!e || !X509_add_ext(x.get(), e.get(), -1)) Fail(std::string("cannot add the extension ") + value);
  };
  add(NID_basic_constraints, ca ? "critical,CA:TRUE" : "critical,CA:FALSE");
  add(NID_key_usage, ca ? "critical,keyCertSign,cRLSign,digitalSignature" : "critical,digitalSignature,keyAgreement");
  add(NID_subject_key_identifier, "hash");
  if (!X509_sign(x.get(), issuer_key != nullptr ? issuer_key : key, EVP_sha256())) Fail("cannot sign " + cn);
  return x;
}

// S/MIME signed, detached, as `openssl smime -sign -text` writes it: what
// Cyclone's access control reads and checks against the permissions CA.
std::string Smime(const std::string& xml, X509* ca, EVP_PKEY* ca_key) {
  const int flags = PKCS7_DETACHED | PKCS7_TEXT;
  Owned<BIO> in(BIO_new_mem_buf(xml.data(), static_cast<int>(xml.size())));
  Owned<PKCS7> p7(PKCS7_sign(ca, ca_key, nullptr, in.get(), flags));
  if (!p7) Fail("cannot sign a document");
  Owned<BIO> again(BIO_new_mem_buf(xml.data(), static_cast<int>(xml.size())));
  Owned<BIO> out(BIO_new(BIO_s_mem()));
  if (!SMIME_write_PKCS7(out.get(), p7.get(), again.get(), flags)) Fail("cannot write S/MIME");
  return BioText(out.get());
}

// xs:dateTime in UTC, `days` from now.
std::string DateTime(double days) {
  const std::time_t t = std::time(nullptr) + static_cast<std::time_t>(days * 86400.0);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

// Everything encrypted and signed: discovery, liveliness, each message
// (rtps_protection) and each sample; joining the domain needs a valid
// certificate and permissions; every topic's reads and writes checked.
std::string GovernanceXml(int domain) {
  std::ostringstream x;
  x << R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id>)"
    << domain << R"(</id></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
  return x.str();
}

// Text for an XML element or attribute: the five characters XML gives a
// meaning escaped. Names are checked to a safe alphabet before they get
// here; topics and names pass through this all the same, so that no input
// can make a signed permissions file malformed.
std::string XmlEscaped(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    switch (ch) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

std::string PermissionsXml(const std::string& name, int domain, const std::vector<std::string>& publish,
                           double valid_days, double valid_from_days) {
  std::ostringstream x;
  x << R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")"
    << XmlEscaped(name) << R"(">
      <subject_name>)"
    << XmlEscaped(SubjectOf(name)) << R"(</subject_name>
      <validity>
        <not_before>)"
    << DateTime(valid_from_days) << R"(</not_before>
        <not_after>)"
    << DateTime(valid_from_days + valid_days) << R"(</not_after>
      </validity>
      <allow_rule>
        <domains><id>)"
    << domain << R"(</id></domains>
        <publish>
          <topics>
)";
  for (const std::string& t : publish) x << "            <topic>" << XmlEscaped(t) << "</topic>\n";
  x << R"(          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>rt/fpr/*</topic>
            <topic>rt/clock</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
  return x.str();
}

}  // namespace

std::vector<std::string> DronePublishes(int drone) {
  const std::string d = "rt/fpr/drone" + std::to_string(drone);
  return {d + "/zeta", d + "/status", d + "/pose", "rt/fpr/lockstep/drone" + std::to_string(drone)};
}

std::vector<std::string> OperatorPublishes() {
  return {"rt/fpr/operator/reference", "rt/fpr/operator/command", "rt/fpr/lockstep/operator"};
}

void CheckParticipantName(const std::string& name) {
  const auto safe = [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
  };
  const bool ok = !name.empty() && name.size() <= 64 && safe(name[0]) && name[0] != '_' && name[0] != '-' &&
                  std::all_of(name.begin(), name.end(), safe);
  if (!ok) {
    throw ConfigError("fpr-keys: the name '" + name +
                      "' is not a participant's name: 1 to 64 of letters, digits, '_' and '-', starting with a letter "
                      "or a digit (it becomes a folder, a certificate's CN and a permissions grant)");
  }
}

DdsSecurityFiles SecurityFilesIn(const std::string& keys_dir, const std::string& name) {
  CheckParticipantName(name);
  const fs::path d(keys_dir);
  DdsSecurityFiles f{(d / "identity_ca.pem").string(),
                     (d / name / "cert.pem").string(),
                     (d / name / "key.pem").string(),
                     (d / "permissions_ca.pem").string(),
                     (d / "governance.p7s").string(),
                     (d / name / "permissions.p7s").string(),
                     ""};
  for (const std::string* p :
       {&f.identity_ca, &f.certificate, &f.private_key, &f.permissions_ca, &f.governance, &f.permissions}) {
    if (!fs::exists(*p)) {
      throw ConfigError(*p + ": missing (make the robot's keys with fpr-keys init --out " + keys_dir + ")");
    }
  }
  if (fs::exists(d / "identity_crl.pem")) f.crl = (d / "identity_crl.pem").string();
  return f;
}

void IssueParticipant(const std::string& dir, const std::string& name, int domain,
                      const std::vector<std::string>& publish, double valid_days, double valid_from_days,
                      bool replace) {
  CheckParticipantName(name);
  const fs::path d(dir);
  // A reserved name is that participant's: droneK writes drone K's topics
  // only, operator the operator's (else `--name drone0 --drone 1` made a
  // drone 0 that wrote drone 1's topics).
  if (name == "operator" && publish != OperatorPublishes()) {
    throw ConfigError("fpr-keys: the name 'operator' is the operator's identity: issue it with --operator");
  }
  if (name.size() > 5 && name.rfind("drone", 0) == 0 &&
      std::all_of(name.begin() + 5, name.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
    const int k = std::atoi(name.c_str() + 5);
    if (publish != DronePublishes(k)) {
      throw ConfigError("fpr-keys: the name '" + name + "' is drone " + std::to_string(k) +
                        "'s identity: it publishes only drone " + std::to_string(k) + "'s topics (--drone " +
                        std::to_string(k) + ")");
    }
  }
  const fs::path mine = d / name;
  if (PathExists(mine / "cert.pem") || PathExists(mine / "permissions.xml")) {
    if (!replace) {
      throw ConfigError(mine.string() +
                        ": this identity exists: --force replaces it (with a new key and certificate; "
                        "revoke the old one if it may be in other hands)");
    }
    // Replaced only by itself: the same topics as its permissions grant.
    const std::string old = Read(mine / "permissions.xml");
    std::string wanted;
    for (const std::string& t : publish) wanted += "            <topic>" + XmlEscaped(t) + "</topic>\n";
    if (old.find("<publish>\n          <topics>\n" + wanted + "          </topics>") == std::string::npos) {
      throw ConfigError(mine.string() +
                        ": this identity publishes other topics than asked: --force replaces an "
                        "identity only with its own (issue a new name instead)");
    }
  }
  if (PathExists(mine) && !IsDirectory(mine)) throw ConfigError(mine.string() + ": is not a folder");
  const Owned<X509> id_ca = LoadCert(d / "identity_ca.pem"), perm_ca = LoadCert(d / "permissions_ca.pem");
  const Owned<EVP_PKEY> id_key = LoadKey(d / "identity_ca.key"), perm_key = LoadKey(d / "permissions_ca.key");
  fs::create_directories(d / name);
  const Owned<EVP_PKEY> key = NewKey();
  const Owned<X509> cert = MakeCert(name, key.get(), id_ca.get(), id_key.get(), false, valid_days, valid_from_days, 0);
  Write(d / name / "key.pem", KeyPem(key.get()), true);
  Write(d / name / "cert.pem", CertPem(cert.get()), false);
  const std::string xml = PermissionsXml(name, domain, publish, valid_days, valid_from_days);
  Write(d / name / "permissions.xml", xml, false);
  Write(d / name / "permissions.p7s", Smime(xml, perm_ca.get(), perm_key.get()), false);
}

void MakeKeySet(const std::string& dir, const KeySetConfig& c, bool force) {
  const fs::path d(dir);
  if (c.drones < 1 || c.drones > 32) throw ConfigError("fpr-keys: " + std::to_string(c.drones) + " drones (1 to 32)");
  if (fs::exists(d / "identity_ca.pem") && !force) {
    throw ConfigError(dir +
                      " already holds a key set (identity_ca.pem): --force replaces it, and every drone then "
                      "needs its new files");
  }
  fs::create_directories(d);
  // The CAs outlive what they sign by a year.
  const double ca_days = c.valid_days + 365;
  for (const char* ca : {"identity_ca", "permissions_ca"}) {
    const Owned<EVP_PKEY> key = NewKey();
    const Owned<X509> cert =
        MakeCert(std::string("fpr ") + (ca[0] == 'i' ? "identity CA" : "permissions CA"), key.get(), nullptr, nullptr,
                 true, ca_days, std::min(0.0, c.valid_from_days), ca[0] == 'i' ? 1 : 2);
    Write(d / (std::string(ca) + ".key"), KeyPem(key.get()), true);
    Write(d / (std::string(ca) + ".pem"), CertPem(cert.get()), false);
  }
  {
    const Owned<X509> perm_ca = LoadCert(d / "permissions_ca.pem");
    const Owned<EVP_PKEY> perm_key = LoadKey(d / "permissions_ca.key");
    const std::string xml = GovernanceXml(c.domain);
    Write(d / "governance.xml", xml, false);
    Write(d / "governance.p7s", Smime(xml, perm_ca.get(), perm_key.get()), false);
  }
  for (int i = 0; i < c.drones; ++i) {
    IssueParticipant(dir, "drone" + std::to_string(i), c.domain, DronePublishes(i), c.valid_days, c.valid_from_days,
                     true);
  }
  IssueParticipant(dir, "operator", c.domain, OperatorPublishes(), c.valid_days, c.valid_from_days, true);
  for (const std::string& e : c.extra) {
    IssueParticipant(dir, e, c.domain, DronePublishes(c.extra_as_drone), c.valid_days, c.valid_from_days, true);
  }
}

std::string CertificateWarning(const CertificateInfo& c, long long now_unix, double warn_days) {
  const auto when = [](long long t) {
    const std::time_t tt = static_cast<std::time_t>(t);
    std::tm tm{};
    gmtime_r(&tt, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
    return std::string(buf);
  };
  if (now_unix < c.not_before_unix) return c.subject + ": not valid before " + when(c.not_before_unix);
  if (now_unix >= c.not_after_unix) return c.subject + ": expired " + when(c.not_after_unix) + " (fpr-keys issue)";
  const double days = static_cast<double>(c.not_after_unix - now_unix) / 86400.0;
  if (days <= warn_days) {
    return c.subject + ": expires in " + std::to_string(static_cast<int>(days)) + " days (" + when(c.not_after_unix) +
           "): make its successor with fpr-keys issue";
  }
  return "";
}

namespace {

std::string SerialHex(const ASN1_INTEGER* serial) {
  Owned<BIGNUM> bn(ASN1_INTEGER_to_BN(serial, nullptr));
  if (!bn) Fail("cannot read a serial number");
  char* hex = BN_bn2hex(bn.get());
  std::string out = hex != nullptr ? hex : "";
  OPENSSL_free(hex);
  return out;
}

}  // namespace

std::string CertificateSerial(const std::string& pem_file) {
  return SerialHex(X509_get0_serialNumber(LoadCert(pem_file).get()));
}

std::vector<std::string> RevokedSerials(const std::string& dir) {
  const fs::path p = fs::path(dir) / "identity_crl.pem";
  std::vector<std::string> out;
  if (!fs::exists(p)) return out;
  const Owned<X509_CRL> crl = LoadCrl(p);
  STACK_OF(X509_REVOKED)* revoked = X509_CRL_get_REVOKED(crl.get());
  for (int k = 0; k < sk_X509_REVOKED_num(revoked); ++k) {
    out.push_back(SerialHex(X509_REVOKED_get0_serialNumber(sk_X509_REVOKED_value(revoked, k))));
  }
  return out;
}

std::string RevokeParticipant(const std::string& dir, const std::string& name) {
  CheckParticipantName(name);
  const fs::path d(dir);
  const Owned<X509> ca = LoadCert(d / "identity_ca.pem");
  const Owned<EVP_PKEY> ca_key = LoadKey(d / "identity_ca.key");
  const Owned<X509> cert = LoadCert(d / name / "cert.pem");
  if (X509_check_issued(ca.get(), cert.get()) != X509_V_OK) {
    throw ConfigError((d / name / "cert.pem").string() + ": not issued by this set's identity CA");
  }
  const std::string serial = SerialHex(X509_get0_serialNumber(cert.get()));
  const fs::path path = d / "identity_crl.pem";
  Owned<X509_CRL> crl(fs::exists(path) ? LoadCrl(path).release() : X509_CRL_new());
  if (!crl) Fail("cannot make a revocation list");
  for (const std::string& s : RevokedSerials(dir)) {
    if (s == serial) return serial;
  }
  // Valid from now until the CA expires: a list past its next update makes
  // OpenSSL refuse every certificate, so it must not run out before them.
  Owned<ASN1_TIME> now(ASN1_TIME_new());
  X509_gmtime_adj(now.get(), 0);
  X509_CRL_set_version(crl.get(), 1);  // v2
  X509_CRL_set_issuer_name(crl.get(), X509_get_subject_name(ca.get()));
  X509_CRL_set1_lastUpdate(crl.get(), now.get());
  X509_CRL_set1_nextUpdate(crl.get(), X509_get0_notAfter(ca.get()));
  X509_REVOKED* r = X509_REVOKED_new();
  if (r == nullptr || !X509_REVOKED_set_serialNumber(r, X509_get_serialNumber(cert.get())) ||
      !X509_REVOKED_set_revocationDate(r, now.get()) || !X509_CRL_add0_revoked(crl.get(), r)) {
    X509_REVOKED_free(r);
    Fail("cannot add " + name + " to the revocation list");
  }
  X509_CRL_sort(crl.get());
  if (!X509_CRL_sign(crl.get(), ca_key.get(), EVP_sha256())) Fail("cannot sign the revocation list");
  Owned<BIO> b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509_CRL(b.get(), crl.get())) Fail("cannot write the revocation list");
  Write(path, BioText(b.get()), false);
  return serial;
}

CertificateInfo ReadCertificate(const std::string& pem_file) {
  const Owned<X509> c = LoadCert(pem_file);
  CertificateInfo info;
  char buf[256];
  X509_NAME_oneline(X509_get_subject_name(c.get()), buf, sizeof buf);
  info.subject = buf;
  std::tm tm{};
  if (ASN1_TIME_to_tm(X509_get0_notBefore(c.get()), &tm)) info.not_before_unix = timegm(&tm);
  if (ASN1_TIME_to_tm(X509_get0_notAfter(c.get()), &tm)) info.not_after_unix = timegm(&tm);
  return info;
}

}  // namespace fpr::comms
