// What the fuzz targets share: how a finding is reported, a scratch directory for the decoders
// that read files, and a reader of the few structured bytes some targets take first.
//
// A finding is anything the decoder's contract does not allow: a sanitizer report (ASan, UBSan:
// they abort), an exception of another type than the decoder's documented error, or a
// property the target checks (a round trip that changes the sample). finding() aborts, so
// libFuzzer saves the input as crash-<sha1> and stops.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <typeinfo>

#include <unistd.h>

namespace palpate::fuzz {

[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "\n==FINDING== %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// For a catch (...) after the documented error's handler: names what escaped.
[[noreturn]] inline void unexpected_exception(const char* decoder) {
  try {
    throw;
  } catch (const std::exception& e) {
    finding(std::string(decoder) + " threw " + typeid(e).name() + " instead of its documented error: " + e.what());
  } catch (...) {
    finding(std::string(decoder) + " threw a non-std::exception");
  }
}

/// A directory of this process's own under $TMPDIR (or /tmp), made on first use and removed at
/// a normal exit (fuzz/run points TMPDIR into build/fuzz, so a crash leaves it there, not in
/// /tmp). Fuzzers run one input at a time, so one file name per role is enough.
inline std::string& scratch_path() {
  static std::string path;
  return path;
}
inline void remove_scratch() { std::filesystem::remove_all(scratch_path()); }
inline const std::string& scratch_dir() {
  std::string& dir = scratch_path();
  if (dir.empty()) {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/palpate_fuzz.XXXXXX";
    if (!::mkdtemp(pattern.data())) finding("cannot make a scratch directory " + pattern);
    dir = pattern;
    std::atexit(remove_scratch);
  }
  return dir;
}

/// Writes bytes to scratch_dir()/name and returns the path.
inline std::string write_scratch(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) finding("cannot write " + path);
  return path;
}

/// The mesh loader child (palpate_mesh_loader, UBSan only: see fuzz/CMakeLists.txt) writes a
/// sanitizer report to scratch_dir()/child_ubsan.<pid>, never into its error text, which the
/// input can steer. child_sanitizer_init() points it there (children read UBSAN_OPTIONS from
/// the environment they inherit); child_sanitizer_check() turns a report into a finding.
inline std::string child_log_prefix() { return scratch_dir() + "/child_ubsan"; }
inline void child_sanitizer_init() {
  // Only undefined behaviour: a signal inside assimp is the child's to die of, and the
  // parent's to name ("loader died of signal 11"), as designed (mesh_loader.cpp).
  const std::string options = "log_path=" + child_log_prefix() +
                              ":halt_on_error=1:print_stacktrace=1:handle_segv=0:handle_sigbus=0:handle_abort=0"
                              ":handle_sigfpe=0:handle_sigill=0";
  ::setenv("UBSAN_OPTIONS", options.c_str(), 1);
}
inline void child_sanitizer_check() {
  for (const auto& e : std::filesystem::directory_iterator(scratch_dir()))
    if (e.path().filename().string().rfind("child_ubsan", 0) == 0) {
      std::ifstream in(e.path());
      std::string report((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      finding("the mesh loader child: " + report);
    }
}

/// Takes fixed-size fields from the front of an input; past its end every field reads 0.
class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : p_(data), n_(size) {}
  uint8_t u8() { return n_ ? (--n_, *p_++) : 0; }
  uint32_t u32() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(u8()) << (8 * i);
    return v;
  }
  const uint8_t* data() const { return p_; }
  size_t size() const { return n_; }

 private:
  const uint8_t* p_;
  size_t n_;
};

}  // namespace palpate::fuzz
