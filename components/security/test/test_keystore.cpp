// The keystore's files are checked by the openssl program (an independent reader), and every
// kind of bad key material is refused with a message naming the file and the reason.
#include <palpate/security/keystore.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace palpate::security;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::trunc) << text; }

int sh(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()); }

class Keystore : public ::testing::Test {
 protected:
  void SetUp() override {
    root = fs::temp_directory_path() / ("palpate_keystore_test_" + std::to_string(::getpid()));
    fs::remove_all(root);
    ks = (root / "keystore").string();
    create_keystore(ks);
    create_enclave(ks, "/palpate/mtm");
    write_permissions(ks, "/palpate/mtm", Grant{{"rt/MTMR/measured_js"}, {"rt/MTMR/servo_jf"}});
    dir = enclave_dir(ks, "/palpate/mtm");
  }
  void TearDown() override { fs::remove_all(root); }
  std::string error_of(const EnclaveFiles& f) {
    try {
      check_enclave(f, std::time(nullptr));
    } catch (const SecurityError& e) {
      return e.what();
    }
    return "";
  }
  fs::path root;
  std::string ks, dir;
};

}  // namespace

TEST_F(Keystore, HasSros2sLayoutAndOpensslAcceptsIt) {
  for (const char* f : {"public/ca.cert.pem", "public/identity_ca.cert.pem", "public/permissions_ca.cert.pem",
                        "private/ca.key.pem", "enclaves/governance.xml", "enclaves/governance.p7s"})
    EXPECT_TRUE(fs::exists(ks + "/" + f)) << f;
  for (const char* f : {"cert.pem", "key.pem", "identity_ca.cert.pem", "permissions_ca.cert.pem", "governance.p7s",
                        "permissions.xml", "permissions.p7s"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  // Private keys are the owner's alone, from the moment they exist.
  EXPECT_EQ(fs::status(dir + "/key.pem").permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(fs::status(ks + "/private/ca.key.pem").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(fs::status(ks + "/private").permissions() & fs::perms::all, fs::perms::owner_all);
  EXPECT_EQ(sh("openssl verify -CAfile " + ks + "/public/ca.cert.pem " + dir + "/cert.pem"), 0);
  for (const char* doc : {"governance.p7s", "permissions.p7s"})
    EXPECT_EQ(sh("openssl smime -verify -text -CAfile " + ks + "/public/ca.cert.pem -in " + dir + "/" + doc), 0) << doc;
  // The subject both vendors match: CN=<enclave>,O=palpate.
  FILE* p = popen(("openssl x509 -noout -subject -nameopt RFC2253 -in " + dir + "/cert.pem").c_str(), "r");
  char line[256] = {};
  ASSERT_TRUE(fgets(line, sizeof line, p));
  pclose(p);
  EXPECT_EQ(std::string(line), "subject=CN=/palpate/mtm,O=palpate\n");
  EXPECT_NE(slurp(dir + "/permissions.xml").find("<subject_name>CN=/palpate/mtm,O=palpate</subject_name>"),
            std::string::npos);
}

TEST_F(Keystore, AGoodEnclaveChecksAndReportsItsGrant) {
  const IdentityInfo info = check_enclave(enclave_files(dir), std::time(nullptr));
  EXPECT_EQ(info.subject, "CN=/palpate/mtm,O=palpate");
  EXPECT_EQ(info.publish, std::vector<std::string>{"rt/MTMR/measured_js"});
  EXPECT_EQ(info.subscribe, std::vector<std::string>{"rt/MTMR/servo_jf"});
  EXPECT_GT(info.not_after_s, std::time(nullptr) + 3000L * 86400);
}

TEST_F(Keystore, AMissingFileIsNamed) {
  fs::remove(dir + "/permissions.p7s");
  EXPECT_EQ(error_of(enclave_files(dir)), dir + "/permissions.p7s: missing (the enclave's permissions)");
}

TEST_F(Keystore, AnEncryptedKeyNeedsItsPassword) {
  EnclaveOptions o;
  o.key_password = "s3cret";
  create_enclave(ks, "/palpate/locked", o);
  write_permissions(ks, "/palpate/locked", Grant{{"rt/a"}, {}});
  EnclaveFiles f = enclave_files(enclave_dir(ks, "/palpate/locked"));
  EXPECT_NE(slurp(f.key).find("ENCRYPTED"), std::string::npos);
  EXPECT_NE(error_of(f).find(f.key + ": the key is encrypted and no password was given"), std::string::npos);
  f.key_password = "wrong";
  EXPECT_EQ(error_of(f), f.key + ": the password does not open the key");
  f.key_password = "s3cret";
  EXPECT_EQ(error_of(f), "");
}

TEST_F(Keystore, ATamperedPermissionsFileFailsItsSignature) {
  std::string p7s = slurp(dir + "/permissions.p7s");
  const auto at = p7s.find("rt/MTMR/measured_js");
  ASSERT_NE(at, std::string::npos);
  p7s.replace(at, 19, "rt/MTMR/servo_jf___");  // grant itself the command topic
  spit(dir + "/permissions.p7s", p7s);
  const std::string e = error_of(enclave_files(dir));
  EXPECT_EQ(e.rfind(dir + "/permissions.p7s: its signature does not verify against " + dir +
                        "/permissions_ca.cert.pem", 0),
            0u)
      << e;
}

TEST_F(Keystore, AGovernanceThatDoesNotParseIsNamed) {
  spit(dir + "/governance.p7s", smime_sign("<dds><domain_access_rules>", ks + "/public/ca.cert.pem",
                                           ks + "/private/ca.key.pem"));
  const std::string e = error_of(enclave_files(dir));
  EXPECT_EQ(e.rfind(dir + "/governance.p7s: the signed document does not parse as XML", 0), 0u) << e;
  spit(dir + "/governance.p7s", "not S/MIME at all");
  EXPECT_EQ(error_of(enclave_files(dir)).rfind(dir + "/governance.p7s: not an S/MIME signed document", 0), 0u);
}

TEST_F(Keystore, AnExpiredCertificateIsRefused) {
  EnclaveOptions o;
  o.start_offset_days = -10;
  o.valid_days = 1;
  create_enclave(ks, "/palpate/old", o);
  write_permissions(ks, "/palpate/old", Grant{{"rt/a"}, {}});
  const std::string d = enclave_dir(ks, "/palpate/old");
  const std::string e = error_of(enclave_files(d));
  EXPECT_EQ(e.rfind(d + "/cert.pem: expired on ", 0), 0u) << e;
  // openssl agrees it has expired
  EXPECT_NE(sh("openssl verify -CAfile " + ks + "/public/ca.cert.pem " + d + "/cert.pem"), 0);
}

TEST_F(Keystore, AnIdentityOfAnotherCaIsRefused) {
  const std::string other = (root / "other").string();
  create_keystore(other);
  create_enclave(other, "/palpate/mtm");
  fs::copy_file(enclave_dir(other, "/palpate/mtm") + "/cert.pem", dir + "/cert.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(enclave_dir(other, "/palpate/mtm") + "/key.pem", dir + "/key.pem", fs::copy_options::overwrite_existing);
  const std::string e = error_of(enclave_files(dir));
  EXPECT_EQ(e.rfind(dir + "/cert.pem: not signed by " + dir + "/identity_ca.cert.pem", 0), 0u) << e;
}

TEST_F(Keystore, AKeyThatIsNotTheCertificatesIsRefused) {
  create_enclave(ks, "/palpate/other");
  fs::copy_file(enclave_dir(ks, "/palpate/other") + "/key.pem", dir + "/key.pem", fs::copy_options::overwrite_existing);
  EXPECT_EQ(error_of(enclave_files(dir)), dir + "/key.pem: is not the key of " + dir + "/cert.pem");
}

TEST_F(Keystore, PermissionsForAnotherSubjectAreRefused) {
  create_enclave(ks, "/palpate/other");
  write_permissions(ks, "/palpate/other", Grant{{"rt/MTMR/servo_jf"}, {}});
  fs::copy_file(enclave_dir(ks, "/palpate/other") + "/permissions.p7s", dir + "/permissions.p7s",
                fs::copy_options::overwrite_existing);
  EXPECT_EQ(error_of(enclave_files(dir)),
            dir + "/permissions.p7s: no grant for CN=/palpate/mtm,O=palpate (the subject of " + dir + "/cert.pem)");
}

TEST_F(Keystore, BadEnclaveNamesAreRefused) {
  for (const char* bad : {"palpate", "/", "/a//b", "/a/", "/a b", "/a/../b"})
    EXPECT_THROW(enclave_dir(ks, bad), SecurityError) << bad;
  EXPECT_THROW(create_keystore(ks), SecurityError);  // never overwrites a CA
}
