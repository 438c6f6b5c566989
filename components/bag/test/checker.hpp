// Runs the independent MCAP checker (tests/checkers/mcap_check.mjs, node + @mcap/core) on a
// file and parses its JSON summary.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace palpate::bag::test {

struct CheckResult {
  int exit_code = -1;
  std::string stdout_text, stderr_text;
  nlohmann::json summary;  ///< null unless exit_code == 0
};

CheckResult run_mcap_check(const std::string& mcap_path);

}  // namespace palpate::bag::test
