#include <palpate/security/security_command.hpp>
#include <palpate/security/keystore.hpp>

#include <palpate/base/data_path.hpp>

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>

namespace palpate::security {

SecurityCommand::SecurityCommand(CLI::App& app) {
  security_ = app.add_subcommand("security", "DDS-Security key material in SROS2's layout (docs/security.md)");
  security_->require_subcommand(1);
  keystore_ = security_->add_subcommand("create-keystore", "a CA and the signed governance");
  keystore_->add_option("DIR", dir_, "keystore directory")->required();
  enclave_ = security_->add_subcommand("create-enclave", "an identity (key, certificate) for one enclave");
  enclave_->add_option("DIR", dir_, "keystore directory")->required();
  enclave_->add_option("NAME", name_, "enclave, e.g. /palpate/mtm")->required();
  enclave_->add_option("--days", days_, "validity of the certificate, days")->check(CLI::PositiveNumber);
  enclave_->add_option("--start-days", start_days_, "start of the validity relative to now, days (negative: past)");
  enclave_->add_option("--key-password-env", password_env_,
                       "encrypt key.pem with the password in this environment variable");
  permissions_ = security_->add_subcommand(
      "create-permissions",
      "permissions for every process of a graph, from its components' ports (makes missing enclaves)");
  permissions_->add_option("DIR", dir_, "keystore directory")->required();
  permissions_->add_option("GRAPH", graph_, "graph file (YAML)")->required();
  permissions_->add_option("--launcher", launcher_, "bringup/launch (default: the install's)");
  permissions_->add_option("--container", container_, "container executable for the launcher's --describe");
  grant_ = security_->add_subcommand("grant", "permissions for one enclave, by ROS topic names");
  grant_->add_option("DIR", dir_, "keystore directory")->required();
  grant_->add_option("NAME", name_, "enclave (made if missing)")->required();
  grant_->add_option("--publish", publish_, "topics it may publish, e.g. /MTMR/servo_jf ('*' matches any)");
  grant_->add_option("--subscribe", subscribe_, "topics it may subscribe to");
  check_ = security_->add_subcommand("check", "read and check every file of one enclave");
  check_->add_option("DIR", dir_, "keystore directory")->required();
  check_->add_option("NAME", name_, "enclave")->required();
}

namespace {

// Runs argv (no shell: the graph path goes to the launcher as one argument, whatever it holds)
// and returns its stdout and exit status; its stderr stays the user's.
std::pair<std::string, int> run_capture(const std::vector<std::string>& argv) {
  std::vector<char*> args;  // before the pipe: nothing below allocates while its ends are open
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  int out_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0) throw SecurityError("cannot run " + argv[0] + ": " + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  int rc = posix_spawn_file_actions_init(&actions);
  if (rc == 0) rc = posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  if (rc == 0) rc = posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  pid_t pid = 0;
  if (rc == 0) rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_pipe[1]);
  if (rc != 0) {
    ::close(out_pipe[0]);
    throw SecurityError("cannot run " + argv[0] + ": " + std::strerror(rc));
  }
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::read(out_pipe[0], buf, sizeof buf)) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    out.append(buf, static_cast<size_t>(n));
  }
  ::close(out_pipe[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return {out, WIFEXITED(status) ? WEXITSTATUS(status) : 128};
}

/// "/MTMR/servo_jf" → "rt/MTMR/servo_jf" (the DDS name the permissions match); "*" stays.
std::string dds_topic(const std::string& ros_topic) {
  if (ros_topic.empty() || (ros_topic[0] != '/' && ros_topic != "*"))
    throw SecurityError("topic '" + ros_topic + "': expected a ROS name such as /MTMR/servo_jf, or *");
  return ros_topic == "*" ? ros_topic : "rt" + ros_topic;
}

}  // namespace

int SecurityCommand::create_permissions() {
  const std::string launcher = launcher_.empty() ? data_dir() + "/bringup/launch" : launcher_;
  std::vector<std::string> argv{"/usr/bin/python3", launcher, "--describe", graph_, "--describe-format", "json"};
  if (!container_.empty()) argv.insert(argv.end(), {"--container", container_});
  const auto [out, status] = run_capture(argv);
  if (status != 0) throw SecurityError(graph_ + ": the launcher cannot describe the graph (exit " + std::to_string(status) + ")");
  nlohmann::json description;
  try {
    description = nlohmann::json::parse(out);
  } catch (const std::exception& e) {
    throw SecurityError(graph_ + ": the launcher's description is not JSON (" + e.what() + ")");
  }
  // Endpoints are "process/component.port": a process's grant is what its endpoints touch.
  std::map<std::string, std::set<std::string>> publish, subscribe;
  for (const auto& t : description["topics"]) {
    const std::string dds_topic = "rt" + t["topic"].get<std::string>();
    for (const char* role : {"producers", "consumers"})
      for (const auto& e : t[role]) {
        const std::string endpoint = e.get<std::string>();
        const std::string process = endpoint.substr(0, endpoint.find('/'));
        (std::string(role) == "producers" ? publish : subscribe)[process].insert(dds_topic);
      }
  }
  // One grant per enclave: processes that share one get the union of their ports; observers
  // (the monitor, the recorder) read every topic of the graph and write none.
  std::map<std::string, std::pair<std::set<std::string>, std::set<std::string>>> grants;
  for (const auto& p : description["processes"]) {
    const std::string process = p["name"].get<std::string>();
    const std::string enclave = p.value("enclave", "/palpate/" + process);
    if (p["kind"] != "components") {
      std::cerr << "palpate security: process '" << process << "' runs a command: its ports are unknown, so "
                << "no permissions are made for it (enclave " << enclave << ": write its grant by hand)\n";
      continue;
    }
    grants[enclave].first.insert(publish[process].begin(), publish[process].end());
    grants[enclave].second.insert(subscribe[process].begin(), subscribe[process].end());
  }
  for (const auto& o : description.value("observers", nlohmann::json::array()))
    for (const auto& t : description["topics"]) grants[o.get<std::string>()].second.insert("rt" + t["topic"].get<std::string>());
  int made = 0;
  for (const auto& [enclave, topics] : grants) {
    if (!std::filesystem::exists(enclave_dir(dir_, enclave) + "/cert.pem")) {
      create_enclave(dir_, enclave);
      ++made;
    }
    Grant g;
    g.publish.assign(topics.first.begin(), topics.first.end());
    g.subscribe.assign(topics.second.begin(), topics.second.end());
    write_permissions(dir_, enclave, g);
    std::cout << enclave << ": publish " << g.publish.size() << ", subscribe " << g.subscribe.size() << " topics\n";
  }
  std::cout << "permissions written in " << dir_ << "/enclaves (" << made << " new enclaves)\n";
  return 0;
}

int SecurityCommand::run() {
  try {
    if (keystore_->parsed()) {
      create_keystore(dir_);
      std::cout << "keystore " << dir_ << ": CA public/ca.cert.pem, governance enclaves/governance.p7s\n";
      return 0;
    }
    if (enclave_->parsed()) {
      EnclaveOptions o;
      o.valid_days = days_;
      o.start_offset_days = start_days_;
      if (!password_env_.empty()) {
        const char* pw = std::getenv(password_env_.c_str());
        if (!pw || !*pw) throw SecurityError("--key-password-env " + password_env_ + ": the variable is empty");
        o.key_password = pw;
      }
      create_enclave(dir_, name_, o);
      std::cout << "enclave " << enclave_dir(dir_, name_) << " (permissions: create-permissions)\n";
      return 0;
    }
    if (permissions_->parsed()) return create_permissions();
    if (grant_->parsed()) {
      if (!std::filesystem::exists(enclave_dir(dir_, name_) + "/cert.pem")) create_enclave(dir_, name_);
      Grant g;
      for (const auto& t : publish_) g.publish.push_back(dds_topic(t));
      for (const auto& t : subscribe_) g.subscribe.push_back(dds_topic(t));
      write_permissions(dir_, name_, g);
      std::cout << name_ << ": publish " << g.publish.size() << ", subscribe " << g.subscribe.size() << " topics\n";
      return 0;
    }
    EnclaveFiles f = enclave_files(enclave_dir(dir_, name_));
    if (const char* pw = std::getenv("PALPATE_SECURITY_KEY_PASSWORD")) f.key_password = pw;
    const IdentityInfo info = check_enclave(f, static_cast<int64_t>(std::time(nullptr)));
    std::cout << "ok: " << info.subject << "\n  publish:";
    for (const auto& t : info.publish) std::cout << " " << t;
    std::cout << "\n  subscribe:";
    for (const auto& t : info.subscribe) std::cout << " " << t;
    std::cout << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "palpate security: error: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace palpate::security
