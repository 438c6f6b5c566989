// `palpate security ...`, registered on the palpate program's CLI11 app (SROS2's verbs):
//
//   palpate security create-keystore DIR
//   palpate security create-enclave DIR NAME [--days D] [--start-days S] [--key-password-env VAR]
//   palpate security create-permissions DIR GRAPH [--launcher PATH] [--container PATH]
//       one enclave per process of the graph (its `enclave:`, else /palpate/<process>), made if
//       missing, allowed to publish exactly the topics its components write and subscribe to
//       exactly those they read (from `bringup/launch --describe`, the container's ports)
//   palpate security grant DIR NAME [--publish TOPIC...] [--subscribe TOPIC...]
//       one enclave's permissions by hand (an observer, a tool, a test's outsider)
//   palpate security check DIR NAME     read and check every file of one enclave
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace palpate::security {

class SecurityCommand {
 public:
  explicit SecurityCommand(CLI::App& app);
  bool selected() const { return security_->parsed(); }
  /// Runs the chosen subcommand; returns the exit status (errors are printed, not thrown).
  int run();

 private:
  int create_permissions();

  CLI::App* security_;
  CLI::App* keystore_;
  CLI::App* enclave_;
  CLI::App* permissions_;
  CLI::App* grant_;
  CLI::App* check_;
  std::vector<std::string> publish_, subscribe_;
  std::string dir_, name_, graph_, launcher_, container_, password_env_;
  double days_ = 3650, start_days_ = 0;
};

}  // namespace palpate::security
