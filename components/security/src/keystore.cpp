#include <palpate/security/keystore.hpp>

#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <tinyxml2.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

namespace palpate::security {
namespace fs = std::filesystem;

namespace {

template <class T, void (*F)(T*)>
struct Deleter {
  void operator()(T* p) const { F(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;

constexpr const char* kOrganization = "palpate";
constexpr int64_t kDay_s = 86400;

/// OpenSSL's queued reason, for an error message (and clears the queue).
std::string openssl_reason() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    out = buf;  // the last is the outermost
  }
  return out.empty() ? "no OpenSSL reason" : out;
}

std::string read_file(const std::string& path, const std::string& role) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw SecurityError(path + ": missing (the enclave's " + role + ")");
  if (!fs::is_regular_file(path, ec)) throw SecurityError(path + ": not a file (the enclave's " + role + ")");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SecurityError(path + ": cannot be read (" + std::strerror(errno) + ")");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A secret (a private key) is created 0600 and never through a symlink, so no other user can
/// read it at any moment; the rest 0644.
void write_file(const std::string& path, const std::string& text, bool secret = false) {
  fs::create_directories(fs::path(path).parent_path());
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, secret ? 0600 : 0644);
  if (fd < 0) throw SecurityError(path + ": cannot be written (" + std::strerror(errno) + ")");
  if (secret) ::fchmod(fd, 0600);  // an existing file keeps its mode through O_TRUNC
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n <= 0) {
      const int e = errno;
      ::close(fd);
      throw SecurityError(path + ": cannot be written (" + std::strerror(e) + ")");
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0) throw SecurityError(path + ": cannot be written (" + std::strerror(errno) + ")");
}

Bio mem_bio(const std::string& text) {
  return Bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
}

std::string bio_text(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return std::string(data, static_cast<size_t>(n));
}

Cert parse_cert(const std::string& pem, const std::string& path) {
  Bio b = mem_bio(pem);
  Cert c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) throw SecurityError(path + ": not a PEM certificate (" + openssl_reason() + ")");
  return c;
}

Cert load_cert(const std::string& path, const std::string& role) { return parse_cert(read_file(path, role), path); }

Key load_key(const std::string& path, const std::string& password) {
  const std::string pem = read_file(path, "private key");
  const bool encrypted = pem.find("ENCRYPTED") != std::string::npos;
  if (encrypted && password.empty())
    throw SecurityError(path + ": the key is encrypted and no password was given ($PALPATE_SECURITY_KEY_PASSWORD)");
  Bio b = mem_bio(pem);
  // A non-empty password is handed over even for a plain key (OpenSSL ignores it then).
  Key k(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, const_cast<char*>(password.c_str())));
  if (!k) {
    ERR_clear_error();
    throw SecurityError(path + (encrypted ? ": the password does not open the key"
                                          : ": not a PEM private key"));
  }
  return k;
}

std::string subject_of(X509* cert) {
  Bio b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  return bio_text(b.get());
}

std::string utc_text(int64_t t_s, const char* format) {
  const time_t t = static_cast<time_t>(t_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, format, &tm);
  return buf;
}

int64_t asn1_time_s(const ASN1_TIME* t) {
  std::tm tm{};
  if (ASN1_TIME_to_tm(t, &tm) != 1) return 0;
  return static_cast<int64_t>(timegm(&tm));
}

/// "CN=a, O=b" and "O=b,CN=a" name the same subject: both vendors compare the attributes.
std::vector<std::string> subject_parts(const std::string& subject) {
  std::vector<std::string> parts;
  std::string cur;
  auto flush = [&] {
    const auto b = cur.find_first_not_of(" \t\n");
    const auto e = cur.find_last_not_of(" \t\n");
    if (b != std::string::npos) parts.push_back(cur.substr(b, e - b + 1));
    cur.clear();
  };
  for (char c : subject) {
    if (c == ',') flush();
    else cur += c;
  }
  flush();
  std::sort(parts.begin(), parts.end());
  return parts;
}

void check_enclave_name(const std::string& enclave) {
  if (enclave.size() < 2 || enclave[0] != '/' || enclave.back() == '/')
    throw SecurityError("enclave '" + enclave + "': expected a path such as /palpate/mtm");
  bool prev_slash = false;
  for (char c : enclave) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/';
    if (!ok || (c == '/' && prev_slash))
      throw SecurityError("enclave '" + enclave + "': names use [A-Za-z0-9_] between single '/'");
    prev_slash = c == '/';
  }
}

Store store_of(X509* ca) {
  Store s(X509_STORE_new());
  X509_STORE_add_cert(s.get(), ca);
  return s;
}

/// The document a signed file carries, verified against `ca` at `now_s`; throws naming `path`.
std::string verified_content(const std::string& path, const std::string& role, X509* ca,
                             const std::string& ca_path, int64_t now_s) {
  const std::string smime = read_file(path, role);
  Bio in = mem_bio(smime);
  BIO* content_raw = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content_raw));
  Bio content(content_raw);
  if (!p7) throw SecurityError(path + ": not an S/MIME signed document (" + openssl_reason() + ")");
  Store store = store_of(ca);
  X509_VERIFY_PARAM_set_time(X509_STORE_get0_param(store.get()), static_cast<time_t>(now_s));
  // The signer must be the CA itself (NOINTERN: certificates carried in the file are not
  // trusted to find it).
  STACK_OF(X509)* signers = sk_X509_new_null();
  sk_X509_push(signers, ca);
  Bio out(BIO_new(BIO_s_mem()));
  const int ok = PKCS7_verify(p7.get(), signers, store.get(), content.get(), out.get(),
                              PKCS7_TEXT | PKCS7_NOINTERN);
  sk_X509_free(signers);
  if (ok != 1)
    throw SecurityError(path + ": its signature does not verify against " + ca_path + " (" + openssl_reason() + ")");
  return bio_text(out.get());
}

/// The XML of a signed document, parsed; throws naming `path` if it is not XML or not a <dds>.
void parse_xml(tinyxml2::XMLDocument& doc, const std::string& xml, const std::string& path, const char* section) {
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw SecurityError(path + ": the signed document does not parse as XML (" + std::string(doc.ErrorStr()) + ")");
  const tinyxml2::XMLElement* root = doc.RootElement();
  if (!root || std::strcmp(root->Name(), "dds") != 0 || !root->FirstChildElement(section))
    throw SecurityError(path + ": the signed document is not a DDS-Security <dds><" + section + "> document");
}

int64_t parse_utc(const char* text) {
  std::tm tm{};
  if (!text || !strptime(text, "%Y-%m-%dT%H:%M:%S", &tm)) return -1;
  return static_cast<int64_t>(timegm(&tm));
}

std::vector<std::string> topics_of(const tinyxml2::XMLElement* rule, const char* kind) {
  std::vector<std::string> out;
  for (auto* k = rule->FirstChildElement(kind); k; k = k->NextSiblingElement(kind))
    for (auto* ts = k->FirstChildElement("topics"); ts; ts = ts->NextSiblingElement("topics"))
      for (auto* t = ts->FirstChildElement("topic"); t; t = t->NextSiblingElement("topic"))
        if (t->GetText()) out.push_back(t->GetText());
  return out;
}

Key new_key() {
  Key k(EVP_EC_gen("P-256"));
  if (!k) throw SecurityError("cannot make an EC P-256 key: " + openssl_reason());
  return k;
}

void add_extension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (!ext) throw SecurityError(std::string("cannot make the extension ") + value + ": " + openssl_reason());
  X509_add_ext(cert, ext, -1);
  X509_EXTENSION_free(ext);
}

/// A certificate for `key` named CN=<common_name>,O=palpate, signed by (issuer, issuer_key),
/// or self-signed if issuer is null.
Cert make_cert(EVP_PKEY* key, const std::string& common_name, bool is_ca, X509* issuer, EVP_PKEY* issuer_key,
               double start_offset_days, double valid_days) {
  Cert c(X509_new());
  X509_set_version(c.get(), 2);
  std::unique_ptr<BIGNUM, Deleter<BIGNUM, BN_free>> serial(BN_new());
  BN_rand(serial.get(), 63, BN_RAND_TOP_ANY, BN_RAND_BOTTOM_ANY);
  BN_to_ASN1_INTEGER(serial.get(), X509_get_serialNumber(c.get()));
  const long start_s = static_cast<long>(start_offset_days * kDay_s);
  X509_gmtime_adj(X509_getm_notBefore(c.get()), start_s);
  X509_gmtime_adj(X509_getm_notAfter(c.get()), start_s + static_cast<long>(valid_days * kDay_s));
  X509_set_pubkey(c.get(), key);
  X509_NAME* name = X509_get_subject_name(c.get());
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC, reinterpret_cast<const unsigned char*>(kOrganization), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, reinterpret_cast<const unsigned char*>(common_name.c_str()),
                             -1, -1, 0);
  X509_set_issuer_name(c.get(), issuer ? X509_get_subject_name(issuer) : name);
  X509* signer = issuer ? issuer : c.get();
  add_extension(c.get(), signer, NID_basic_constraints, is_ca ? "critical,CA:TRUE" : "critical,CA:FALSE");
  add_extension(c.get(), signer, NID_subject_key_identifier, "hash");
  if (!X509_sign(c.get(), issuer ? issuer_key : key, EVP_sha256()))
    throw SecurityError("cannot sign the certificate of " + common_name + ": " + openssl_reason());
  return c;
}

// The text of `parent`'s child `name`, or nullptr if either is missing (tinyxml2's GetText is
// nullptr for an empty element too).
const char* child_text(const tinyxml2::XMLElement* parent, const char* name) {
  const tinyxml2::XMLElement* child = parent ? parent->FirstChildElement(name) : nullptr;
  return child ? child->GetText() : nullptr;
}

std::string cert_pem(X509* c) {
  Bio b(BIO_new(BIO_s_mem()));
  PEM_write_bio_X509(b.get(), c);
  return bio_text(b.get());
}

std::string key_pem(EVP_PKEY* k, const std::string& password) {
  Bio b(BIO_new(BIO_s_mem()));
  const EVP_CIPHER* cipher = password.empty() ? nullptr : EVP_aes_256_cbc();
  PEM_write_bio_PrivateKey(b.get(), k, cipher, reinterpret_cast<const unsigned char*>(password.data()),
                           static_cast<int>(password.size()), nullptr, nullptr);
  return bio_text(b.get());
}

std::string ca_cert_path(const std::string& keystore) { return keystore + "/public/ca.cert.pem"; }
std::string ca_key_path(const std::string& keystore) { return keystore + "/private/ca.key.pem"; }

}  // namespace

std::string enclave_dir(const std::string& keystore, const std::string& enclave) {
  check_enclave_name(enclave);
  return keystore + "/enclaves" + enclave;
}

EnclaveFiles enclave_files(const std::string& d) {
  EnclaveFiles f;
  f.identity_ca = d + "/identity_ca.cert.pem";
  f.cert = d + "/cert.pem";
  f.key = d + "/key.pem";
  f.permissions_ca = d + "/permissions_ca.cert.pem";
  f.governance = d + "/governance.p7s";
  f.permissions = d + "/permissions.p7s";
  return f;
}

IdentityInfo check_enclave(const EnclaveFiles& f, int64_t now_s) {
  ERR_clear_error();
  Cert identity_ca = load_cert(f.identity_ca, "identity CA certificate");
  Cert cert = load_cert(f.cert, "identity certificate");
  Key key = load_key(f.key, f.key_password);
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    throw SecurityError(f.key + ": is not the key of " + f.cert);
  }
  {
    Store store = store_of(identity_ca.get());
    X509_VERIFY_PARAM_set_time(X509_STORE_get0_param(store.get()), static_cast<time_t>(now_s));
    StoreCtx ctx(X509_STORE_CTX_new());
    X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
    if (X509_verify_cert(ctx.get()) != 1) {
      const int err = X509_STORE_CTX_get_error(ctx.get());
      // The certificate that failed: this identity's, or its CA's (a CA not valid yet, expired).
      X509* bad = X509_STORE_CTX_get_current_cert(ctx.get());
      if (!bad) bad = cert.get();
      const std::string who = X509_cmp(bad, cert.get()) == 0 ? f.cert : f.identity_ca;
      std::string why = X509_verify_cert_error_string(err);
      if (err == X509_V_ERR_CERT_HAS_EXPIRED)
        why = "expired on " + utc_text(asn1_time_s(X509_get0_notAfter(bad)), "%Y-%m-%d %H:%M:%S UTC");
      else if (err == X509_V_ERR_CERT_NOT_YET_VALID)
        why = "not valid before " + utc_text(asn1_time_s(X509_get0_notBefore(bad)), "%Y-%m-%d %H:%M:%S UTC");
      else if (err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY || err == X509_V_ERR_CERT_SIGNATURE_FAILURE)
        why = "not signed by " + f.identity_ca + " (" + why + ")";
      ERR_clear_error();
      throw SecurityError(who + ": " + why);
    }
  }
  IdentityInfo info;
  info.subject = subject_of(cert.get());
  info.not_after_s = asn1_time_s(X509_get0_notAfter(cert.get()));

  Cert permissions_ca = load_cert(f.permissions_ca, "permissions CA certificate");
  {
    tinyxml2::XMLDocument doc;
    parse_xml(doc, verified_content(f.governance, "governance", permissions_ca.get(), f.permissions_ca, now_s),
              f.governance, "domain_access_rules");
  }
  tinyxml2::XMLDocument doc;
  parse_xml(doc, verified_content(f.permissions, "permissions", permissions_ca.get(), f.permissions_ca, now_s),
            f.permissions, "permissions");
  const auto want = subject_parts(info.subject);
  const tinyxml2::XMLElement* grant = nullptr;
  for (auto* g = doc.RootElement()->FirstChildElement("permissions")->FirstChildElement("grant"); g;
       g = g->NextSiblingElement("grant")) {
    auto* s = g->FirstChildElement("subject_name");
    if (s && s->GetText() && subject_parts(s->GetText()) == want) {
      grant = g;
      break;
    }
  }
  if (!grant) throw SecurityError(f.permissions + ": no grant for " + info.subject + " (the subject of " + f.cert + ")");
  const auto* validity = grant->FirstChildElement("validity");
  const int64_t not_before = parse_utc(child_text(validity, "not_before"));
  const int64_t not_after = parse_utc(child_text(validity, "not_after"));
  if (not_before < 0 || not_after < 0)
    throw SecurityError(f.permissions + ": the grant for " + info.subject + " has no readable <validity>");
  if (now_s < not_before || now_s > not_after)
    throw SecurityError(f.permissions + ": the grant for " + info.subject + " is valid from " +
                        utc_text(not_before, "%Y-%m-%dT%H:%M:%S") + " to " + utc_text(not_after, "%Y-%m-%dT%H:%M:%S") +
                        ", not now");
  for (auto* rule = grant->FirstChildElement("allow_rule"); rule; rule = rule->NextSiblingElement("allow_rule")) {
    for (auto& t : topics_of(rule, "publish")) info.publish.push_back(t);
    for (auto& t : topics_of(rule, "subscribe")) info.subscribe.push_back(t);
  }
  return info;
}

std::string governance_xml() {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>230</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string permissions_xml(const std::string& subject, const std::string& grant_name, const Grant& grant,
                            int64_t not_before_s, int64_t not_after_s) {
  std::ostringstream x;
  x << R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")" << xml_escape(grant_name) << R"(">
      <subject_name>)" << xml_escape(subject) << R"(</subject_name>
      <validity>
        <not_before>)" << utc_text(not_before_s, "%Y-%m-%dT%H:%M:%S") << R"(</not_before>
        <not_after>)" << utc_text(not_after_s, "%Y-%m-%dT%H:%M:%S") << R"(</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>0</min><max>230</max></id_range>
        </domains>
)";
  auto block = [&](const char* kind, const std::vector<std::string>& topics) {
    if (topics.empty()) return;
    x << "        <" << kind << ">\n          <topics>\n";
    for (const auto& t : topics) x << "            <topic>" << xml_escape(t) << "</topic>\n";
    x << "          </topics>\n        </" << kind << ">\n";
  };
  block("publish", grant.publish);
  block("subscribe", grant.subscribe);
  x << R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
  return x.str();
}

std::string smime_sign(const std::string& text, const std::string& signer_cert_file, const std::string& signer_key_file) {
  Cert cert = load_cert(signer_cert_file, "CA certificate");
  Key key = load_key(signer_key_file, "");
  const int flags = PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM;
  Bio in = mem_bio(text);
  Pkcs7 p7(PKCS7_sign(cert.get(), key.get(), nullptr, in.get(), flags));
  if (!p7) throw SecurityError("cannot sign with " + signer_cert_file + ": " + openssl_reason());
  Bio out(BIO_new(BIO_s_mem()));
  if (SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags) != 1)
    throw SecurityError("cannot sign with " + signer_cert_file + " (S/MIME): " + openssl_reason());
  return bio_text(out.get());
}

void create_keystore(const std::string& keystore) {
  if (fs::exists(ca_cert_path(keystore)))
    throw SecurityError(keystore + ": already a keystore (" + ca_cert_path(keystore) + " exists)");
  fs::create_directories(keystore + "/private");
  fs::permissions(keystore + "/private", fs::perms::owner_all, fs::perm_options::replace);
  Key ca_key = new_key();
  Cert ca = make_cert(ca_key.get(), "palpate CA", true, nullptr, nullptr, 0, 3650);
  const std::string cert = cert_pem(ca.get()), key = key_pem(ca_key.get(), "");
  for (const char* name : {"ca", "identity_ca", "permissions_ca"}) {
    write_file(keystore + "/public/" + name + ".cert.pem", cert);
    write_file(keystore + "/private/" + name + ".key.pem", key, true);
  }
  const std::string gov = governance_xml();
  write_file(keystore + "/enclaves/governance.xml", gov);
  write_file(keystore + "/enclaves/governance.p7s", smime_sign(gov, ca_cert_path(keystore), ca_key_path(keystore)));
}

void create_enclave(const std::string& keystore, const std::string& enclave, const EnclaveOptions& o) {
  const std::string dir = enclave_dir(keystore, enclave);
  Cert ca = load_cert(ca_cert_path(keystore), "keystore's CA certificate");
  Key ca_key = load_key(ca_key_path(keystore), "");
  Key key = new_key();
  Cert cert = make_cert(key.get(), enclave, false, ca.get(), ca_key.get(), o.start_offset_days, o.valid_days);
  write_file(dir + "/key.pem", key_pem(key.get(), o.key_password), true);
  write_file(dir + "/cert.pem", cert_pem(cert.get()));
  const std::string ca_pem = cert_pem(ca.get());
  write_file(dir + "/identity_ca.cert.pem", ca_pem);
  write_file(dir + "/permissions_ca.cert.pem", ca_pem);
  write_file(dir + "/governance.p7s", read_file(keystore + "/enclaves/governance.p7s", "keystore's governance"));
}

void write_permissions(const std::string& keystore, const std::string& enclave, const Grant& grant) {
  const std::string dir = enclave_dir(keystore, enclave);
  Cert cert = load_cert(dir + "/cert.pem", "identity certificate (create the enclave first)");
  // A day before the certificate: Fast DDS reads the grant's times as local time (mktime),
  // so on a host west of UTC a grant starting with the certificate would not be valid yet.
  const std::string xml = permissions_xml(subject_of(cert.get()), enclave, grant,
                                          asn1_time_s(X509_get0_notBefore(cert.get())) - kDay_s,
                                          asn1_time_s(X509_get0_notAfter(cert.get())));
  write_file(dir + "/permissions.xml", xml);
  write_file(dir + "/permissions.p7s", smime_sign(xml, ca_cert_path(keystore), ca_key_path(keystore)));
}

std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace palpate::security
