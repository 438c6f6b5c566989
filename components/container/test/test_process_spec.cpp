// The container's reader of the launcher's specs: every malformed spec is a std::runtime_error
// naming the file and the key.
#include "process_spec.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <unistd.h>

namespace {
std::string error_of(const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / ("palpate_spec_" + std::to_string(::getpid()) + ".yaml")).string();
  std::ofstream(path) << text;
  std::string e;
  try {
    palpate::load_process_spec(path);
  } catch (const std::runtime_error& err) {
    e = err.what();
  }
  std::remove(path.c_str());
  return e.empty() ? e : e.substr(e.find(".yaml: ") + 7);
}
}  // namespace

TEST(ProcessSpec, AListOrMappingWhereAStringBelongsIsNamed) {
  // fuzz/regressions/process_spec/name_is_a_mapping (found by fuzz_process_spec): yaml-cpp's
  // bad conversion escaped, naming neither the file nor the key.
  EXPECT_EQ(error_of("process: p\ncomponents:\n  - {type: t, name: {a: b}}\n"), "components[0].name must be a string");
  EXPECT_EQ(error_of("process: p\ncomponents:\n  - {type: t, name: n, remap: {[a]: b}}\n"),
            "components[0].remap: a key must be a string");
  EXPECT_EQ(error_of("{[a]: b}\n"), "a key must be a string");
}

TEST(ProcessSpec, AWellFormedSpecLoads) {
  const std::string path = (std::filesystem::temp_directory_path() / ("palpate_spec_ok_" + std::to_string(::getpid()) + ".yaml")).string();
  std::ofstream(path) << "process: p\ncomponents:\n  - {type: palpate::X, name: x, remap: {in: /a}}\nqos_overrides: {/a: loop}\n";
  const palpate::ProcessSpec s = palpate::load_process_spec(path);
  std::remove(path.c_str());
  EXPECT_EQ(s.process, "p");
  ASSERT_EQ(s.components.size(), 1u);
  EXPECT_EQ(s.components[0].remap.at("in"), "/a");
  EXPECT_EQ(s.qos_overrides.at("/a"), "loop");
}
