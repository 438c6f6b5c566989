// palpate::security — DDS-Security key material in SROS2's layout, made and checked with
// OpenSSL's libcrypto. No DDS header here: the dds layer maps an enclave's files onto each
// vendor's plugins (participant.hpp's SecurityFiles), and checks them with check_enclave()
// first, so a bad file is a start-up error that names it and nothing starts half-secured.
//
// Layout (what `ros2 security create_keystore / create_enclave` makes, one CA for both roles):
//   KEYSTORE/public/ca.cert.pem            identity_ca.cert.pem, permissions_ca.cert.pem (copies)
//   KEYSTORE/private/ca.key.pem            identity_ca.key.pem, permissions_ca.key.pem (copies)
//   KEYSTORE/enclaves/governance.xml, governance.p7s
//   KEYSTORE/enclaves/<enclave>/cert.pem key.pem identity_ca.cert.pem permissions_ca.cert.pem
//                               governance.p7s permissions.xml permissions.p7s
// An enclave is a ROS-style path ("/palpate/mtm"); its certificate's subject is
// CN=<enclave>,O=palpate, the form both vendors match against the permissions' subject_name.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpate::security {

class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The seven files one participant reads, by role.
struct EnclaveFiles {
  std::string identity_ca;     ///< the CA that signs identities
  std::string cert;            ///< this participant's identity certificate
  std::string key;             ///< its private key (PEM; encrypted if key_password is set)
  std::string permissions_ca;  ///< the CA that signs governance and permissions
  std::string governance;      ///< governance.p7s (S/MIME signed XML)
  std::string permissions;     ///< permissions.p7s
  std::string key_password;    ///< empty: the key is not encrypted
};

/// KEYSTORE/enclaves/<enclave>; throws SecurityError on a name that is not "/a/b".
std::string enclave_dir(const std::string& keystore, const std::string& enclave);
/// The files of SROS2's enclave directory (paths only; nothing is read).
EnclaveFiles enclave_files(const std::string& enclave_directory);

/// What check_enclave found: the identity's subject as the permissions name it, its expiry.
struct IdentityInfo {
  std::string subject;        ///< "CN=/palpate/mtm,O=palpate"
  int64_t not_after_s = 0;    ///< UNIX time
  std::vector<std::string> publish, subscribe;  ///< topic expressions its grant allows
};

/// Reads and checks every file: present and readable, PEM that parses, the key opens (with
/// the password) and matches the certificate, the certificate is signed by identity_ca and
/// valid at `now_s`, governance and permissions are signed by permissions_ca and parse, the
/// permissions hold a grant for the certificate's subject that is valid at `now_s`.
/// Throws SecurityError "<file>: <reason>" on the first failure.
IdentityInfo check_enclave(const EnclaveFiles& files, int64_t now_s);

// --- Making key material (palpate security create-keystore / create-enclave / ...) ---

/// A CA (EC P-256, self-signed, 10 years) and the signed governance of docs/security.md.
/// Throws SecurityError if DIR already holds a keystore or cannot be written.
void create_keystore(const std::string& keystore);

struct EnclaveOptions {
  double valid_days = 3650;       ///< certificate and grant validity
  double start_offset_days = 0;   ///< notBefore relative to now (negative: in the past)
  std::string key_password;       ///< encrypt key.pem (AES-256) with it; empty: plain
};
/// An identity (key + certificate signed by the keystore's CA) and the CA and governance
/// copies for `enclave`. An existing enclave is replaced. Permissions are written apart.
void create_enclave(const std::string& keystore, const std::string& enclave,
                    const EnclaveOptions& options = {});

/// The topics one enclave may publish and subscribe, as DDS topic names ("rt/MTMR/servo_jf").
struct Grant {
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
};
/// permissions.xml for the enclave's certificate (read from its cert.pem), valid as long as
/// the certificate, and permissions.p7s signed by the keystore's CA.
void write_permissions(const std::string& keystore, const std::string& enclave, const Grant& grant);

/// The governance document palpate uses (domains 0..230, the most Cyclone DDS parses):
/// authentication, access control on every topic, discovery and liveliness encrypted, and each
/// submessage encrypted (metadata ENCRYPT: the serialized sample travels inside it). Not
/// SROS2's default (RTPS messages also signed, the payload encrypted a second time): on the
/// closed loop that cost 20 % more CPU for no secrecy the submessage's AES-GCM does not
/// already give (docs/security.md).
std::string governance_xml();
std::string permissions_xml(const std::string& subject, const std::string& grant_name, const Grant& grant,
                            int64_t not_before_s, int64_t not_after_s);
/// `text` with XML's five special characters escaped, for element text and attribute values
/// (the grant's name, subjects, topics, and the file URIs in Cyclone's <Security> block).
std::string xml_escape(const std::string& text);
/// `text` signed as S/MIME (clear text, detached), what `openssl smime -sign -text` makes.
std::string smime_sign(const std::string& text, const std::string& signer_cert_file,
                       const std::string& signer_key_file);

}  // namespace palpate::security
