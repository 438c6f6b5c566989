#include "checker.hpp"

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace palpate::bag::test {

CheckResult run_mcap_check(const std::string& mcap_path) {
  CheckResult r;
  const std::string err_path = mcap_path + ".check_stderr";
  const std::string cmd = "node '" PALPATE_CHECKERS_DIR "/mcap_check.mjs' '" + mcap_path + "' 2>'" + err_path + "'";
  std::FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[65536];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.stdout_text.append(buf, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream err(err_path);
  std::stringstream s;
  s << err.rdbuf();
  r.stderr_text = s.str();
  std::remove(err_path.c_str());
  if (r.exit_code == 0) r.summary = nlohmann::json::parse(r.stdout_text);
  return r;
}

}  // namespace palpate::bag::test
