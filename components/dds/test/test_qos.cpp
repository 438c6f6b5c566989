#include <palpate/base/data_path.hpp>
#include <palpate/dds/participant.hpp>

#include "../src/backends.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

using namespace palpate::dds;

namespace {
std::string error_of(const std::string& yaml) {
  try {
    QosConfig::load_string(yaml, "q.yaml");
  } catch (const QosError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Qos, ShippedFileParsesWithRequiredProfiles) {
  const QosConfig q = QosConfig::load_file(palpate::data_dir() + "/config/qos.yaml");
  const QosProfile& loop = q.profile("loop");
  EXPECT_EQ(loop.reliability, Reliability::best_effort);
  EXPECT_EQ(loop.depth, 1);
  EXPECT_GT(loop.deadline_s, 0);
  EXPECT_EQ(q.profile("command_reliable").reliability, Reliability::reliable);
  EXPECT_EQ(q.profile("scene").durability, Durability::transient_local);
  EXPECT_TRUE(q.profile("sensor_data") == ros2_sensor_data());
  EXPECT_TRUE(q.profile("default") == ros2_default());
  EXPECT_EQ(q.for_topic("/MTMR/servo_jf").name, "command_reliable");
  EXPECT_EQ(q.for_topic("/not/mapped", "loop").name, "loop");
  EXPECT_EQ(q.for_topic("/not/mapped").name, "default");
}

TEST(Qos, ValuesAndBase) {
  const QosConfig q = QosConfig::load_string(
      "profiles:\n  a: {reliability: best_effort, depth: 3, deadline_ms: 2.5, lease_ms: 100}\n"
      "  b: {base: a, reliability: reliable}\ntopics: {/x: b}\n");
  EXPECT_DOUBLE_EQ(q.profile("a").deadline_s, 0.0025);
  EXPECT_DOUBLE_EQ(q.profile("a").lease_s, 0.1);
  EXPECT_EQ(q.profile("b").depth, 3);
  EXPECT_EQ(q.profile("b").reliability, Reliability::reliable);
  EXPECT_EQ(q.for_topic("/x").name, "b");
}

TEST(Qos, ErrorsNameTheProblem) {
  EXPECT_NE(error_of("profiles:\n  a: {relability: reliable}\n").find("unknown key 'relability'"), std::string::npos);
  EXPECT_NE(error_of("profiles:\n  a: {reliability: sometimes}\n").find("'sometimes' is not one of: reliable, best_effort"), std::string::npos);
  EXPECT_NE(error_of("profiles:\n  a: {depth: 0}\n").find("depth"), std::string::npos);
  EXPECT_NE(error_of("profiles:\n  a: {deadline_ms: -1}\n").find("deadline_ms"), std::string::npos);
  EXPECT_NE(error_of("profiles:\n  a: {}\ntopics: {/x: lop}\n").find("unknown profile 'lop'"), std::string::npos);
  EXPECT_NE(error_of("profiles: [1]\n").find("profiles"), std::string::npos);
  EXPECT_NE(error_of("profiles: {a: {}}\nextra: 1\n").find("unknown key 'extra'"), std::string::npos);
  EXPECT_NE(error_of("profiles: {a: {base: zz}}\n").find("unknown profile 'zz'"), std::string::npos);
  EXPECT_NE(error_of("{a: [").find("invalid YAML"), std::string::npos);
  // fuzz/regressions/qos_file/mapping_as_key (found by fuzz_qos_file): a key read as a string
  // escaped as yaml-cpp's bad conversion, naming neither the file nor the key.
  EXPECT_NE(error_of("{{}}").find("q.yaml: top level: a key: expected a string"), std::string::npos);
  EXPECT_NE(error_of("profiles: {a: {}}\ntopics: {/x: [a]}\n").find("topics./x: expected a string"), std::string::npos);
  try {
    QosConfig().profile("lop");
    FAIL();
  } catch (const QosError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown QoS profile 'lop'"), std::string::npos);
  }
  EXPECT_THROW(QosConfig::load_file("/nonexistent/q.yaml"), QosError);
}

TEST(TopicNames, RosConvention) {
  EXPECT_EQ(dds_topic_name("/MTMR/measured_js"), "rt/MTMR/measured_js");
  EXPECT_EQ(ros_topic_name("rt/PSM1/servo_cp"), "/PSM1/servo_cp");
  EXPECT_THROW(dds_topic_name("/a b"), DdsError);
  EXPECT_THROW(dds_topic_name("/a//b"), DdsError);
  EXPECT_THROW(dds_topic_name("/1a"), DdsError);
  EXPECT_THROW(dds_topic_name(""), DdsError);
}

TEST(Backend, Names) {
  EXPECT_EQ(parse_backend("fastdds"), Backend::fast_dds);
  EXPECT_EQ(parse_backend("cyclonedds"), Backend::cyclone_dds);
  EXPECT_THROW(parse_backend("opendds"), DdsError);
}

namespace {
// Sets environment variables for one test and restores them after.
class Env {
 public:
  Env(std::initializer_list<std::pair<const char*, const char*>> vars) {
    for (const char* n : {"PALPATE_DOMAIN_ID", "ROS_DOMAIN_ID", "PALPATE_TRANSPORT", "ROS_LOCALHOST_ONLY",
                          "ROS_AUTOMATIC_DISCOVERY_RANGE", "PALPATE_DDS_BACKEND"}) {
      const char* v = std::getenv(n);
      saved_.emplace_back(n, v ? std::optional<std::string>(v) : std::nullopt);
      ::unsetenv(n);
    }
    for (const auto& [n, v] : vars) ::setenv(n, v, 1);
  }
  ~Env() {
    for (const auto& [n, v] : saved_) v ? ::setenv(n.c_str(), v->c_str(), 1) : ::unsetenv(n.c_str());
  }

 private:
  std::vector<std::pair<std::string, std::optional<std::string>>> saved_;
};
}  // namespace

TEST(Environment, RosDomainIdCarriesOverAndPalpatesWins) {
  {
    Env e({{"ROS_DOMAIN_ID", "42"}});
    EXPECT_EQ(palpate::dds::options_from_env().domain_id, 42);
  }
  {
    Env e({{"ROS_DOMAIN_ID", "42"}, {"PALPATE_DOMAIN_ID", "7"}});
    EXPECT_EQ(palpate::dds::options_from_env().domain_id, 7);
  }
  {
    Env e({{"ROS_DOMAIN_ID", "400"}});
    try {
      palpate::dds::options_from_env();
      FAIL() << "no error";
    } catch (const palpate::dds::DdsError& x) {
      EXPECT_NE(std::string(x.what()).find("ROS_DOMAIN_ID='400'"), std::string::npos) << x.what();
    }
  }
}

TEST(Environment, RosLocalhostSettingsMeanLoopback) {
  palpate::dds::ParticipantOptions network;
  network.transport = palpate::dds::Transport::network;  // e.g. from the QoS file
  {
    Env e({{"ROS_LOCALHOST_ONLY", "1"}});
    EXPECT_EQ(palpate::dds::options_from_env(network).transport, palpate::dds::Transport::loopback);
  }
  {
    Env e({{"ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"}});
    EXPECT_EQ(palpate::dds::options_from_env(network).transport, palpate::dds::Transport::loopback);
  }
  {
    Env e({{"ROS_LOCALHOST_ONLY", "0"}});
    EXPECT_EQ(palpate::dds::options_from_env(network).transport, palpate::dds::Transport::network);
  }
  {
    Env e({{"ROS_LOCALHOST_ONLY", "1"}, {"PALPATE_TRANSPORT", "network"}});
    EXPECT_EQ(palpate::dds::options_from_env().transport, palpate::dds::Transport::network);
  }
}

// Cyclone's configuration string replaces CYCLONEDDS_URI: secured on the network transport the
// operator's URI comes first (its interfaces and peers stay) and palpate's <Security> after it;
// on loopback the URI is left out (it must not add a real interface); unsecured on the network
// palpate passes nothing and Cyclone reads CYCLONEDDS_URI itself.
TEST(CycloneConfig, SecuredOnTheNetworkKeepsTheOperatorsUri) {
  using palpate::dds::Transport;
  palpate::dds::ParticipantOptions o;
  const char* uri = "file:///etc/palpate/cyclone.xml,<CycloneDDS><Domain><General><Interfaces>"
                    "<NetworkInterface name=\"enp3s0\"/></Interfaces></General></Domain></CycloneDDS>";
  o.transport = Transport::network;
  EXPECT_EQ(palpate::dds::detail::cyclone_domain_config(o, uri), "");
  o.enclave = "/palpate/mtm";
  o.security_files = palpate::security::enclave_files("/keys/enclaves/palpate/mtm");
  const std::string secured = palpate::dds::detail::cyclone_domain_config(o, uri);
  ASSERT_EQ(secured.rfind(std::string(uri) + ",<CycloneDDS><Domain id=\"any\"><Security>", 0), 0u) << secured;
  EXPECT_NE(secured.find("<Permissions>file:/keys/enclaves/palpate/mtm/permissions.p7s</Permissions>"), std::string::npos)
      << secured;
  EXPECT_EQ(secured.find("127.0.0.1"), std::string::npos);
  EXPECT_EQ(palpate::dds::detail::cyclone_domain_config(o, nullptr).rfind("<CycloneDDS><Domain id=\"any\"><Security>", 0), 0u);
  o.transport = Transport::loopback;
  const std::string loopback = palpate::dds::detail::cyclone_domain_config(o, uri);
  EXPECT_EQ(loopback.find("enp3s0"), std::string::npos) << loopback;
  EXPECT_NE(loopback.find("<NetworkInterface address=\"127.0.0.1\"/>"), std::string::npos);
  EXPECT_NE(loopback.find("<Security>"), std::string::npos);
}

// How an unsecured Cyclone participant learns a secured palpate participant refuses it: the
// secured one's USER_DATA, read back key by key (ROS 2 writes "enclave=...;" there too).
TEST(CycloneConfig, TheSecurityAnnouncementReadsBack) {
  using namespace palpate::dds::detail;
  EXPECT_EQ(auth_from_user_data(security_user_data()), "DDS:Auth:PKI-DH:1.0");
  EXPECT_EQ(auth_from_user_data("enclave=/palpate/mtm;" + security_user_data()), "DDS:Auth:PKI-DH:1.0");
  EXPECT_EQ(auth_from_user_data("enclave=/palpate/mtm;"), "");
  EXPECT_EQ(auth_from_user_data("xpalpate.security=DDS:Auth:PKI-DH:1.0;"), "");
  EXPECT_EQ(auth_from_user_data("palpate.security=;"), "");
  EXPECT_EQ(auth_from_user_data(""), "");
}
