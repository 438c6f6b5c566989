// DDS-Security key material: security::check_enclave, which every secured participant runs on
// its enclave's files before either vendor reads them — PEM certificates and keys (OpenSSL),
// the key against the certificate, the chain and validity, the S/MIME signatures of governance
// and permissions, their XML (tinyxml2), the grant for the certificate's subject, its validity
// and topics.
//
// A valid keystore with two enclaves (one with a plain key, one with a password-encrypted key)
// is made once at start-up. Input: byte 0 picks the enclave (bit 3) and the file the rest of the
// input replaces (low 3 bits): 0 identity CA, 1 certificate, 2 key, 3 permissions CA,
// 4 governance.p7s, 5 permissions.p7s, both as they are; 6 governance and 7 permissions as XML,
// signed here with the keystore's CA (so the XML checks behind the signature are reached).
// Allowed: security::SecurityError. Anything else (another exception, a sanitizer report, a
// leak) is a finding.
#include "fuzz_support.hpp"

#include <palpate/security/keystore.hpp>

#include <ctime>

namespace {
using namespace palpate::security;

std::string g_keystore;
EnclaveFiles g_enclaves[2];
int64_t g_now_s = 0;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  g_keystore = palpate::fuzz::scratch_dir() + "/keystore";
  create_keystore(g_keystore);
  const Grant grant{{"rt/MTMR/measured_js", "rt/palpate/*"}, {"rt/MTMR/servo_jf"}};
  create_enclave(g_keystore, "/fuzz/plain");
  write_permissions(g_keystore, "/fuzz/plain", grant);
  EnclaveOptions locked;
  locked.key_password = "fuzz-password";
  create_enclave(g_keystore, "/fuzz/locked", locked);
  write_permissions(g_keystore, "/fuzz/locked", grant);
  g_enclaves[0] = enclave_files(enclave_dir(g_keystore, "/fuzz/plain"));
  g_enclaves[1] = enclave_files(enclave_dir(g_keystore, "/fuzz/locked"));
  g_enclaves[1].key_password = locked.key_password;
  g_now_s = std::time(nullptr);
  for (const EnclaveFiles& f : g_enclaves) check_enclave(f, g_now_s);  // both pass as made
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  EnclaveFiles files = g_enclaves[(data[0] >> 3) & 1];
  const int which = data[0] & 7;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  std::string* const roles[] = {&files.identity_ca, &files.cert, &files.key, &files.permissions_ca,
                                &files.governance, &files.permissions, &files.governance, &files.permissions};
  try {
    const std::string content =
        which < 6 ? text
                  : smime_sign(text, g_keystore + "/public/ca.cert.pem", g_keystore + "/private/ca.key.pem");
    *roles[which] = palpate::fuzz::write_scratch("enclave_file", reinterpret_cast<const uint8_t*>(content.data()),
                                                 content.size());
  } catch (const SecurityError& e) {
    palpate::fuzz::finding(std::string("cannot sign the input: ") + e.what());
  }
  try {
    check_enclave(files, g_now_s);
  } catch (const SecurityError&) {
    return 0;
  } catch (...) {
    palpate::fuzz::unexpected_exception("security::check_enclave");
  }
  return 0;
}
