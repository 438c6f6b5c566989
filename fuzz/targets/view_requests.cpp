// What a browser or Foxglove client sends the live view (components/view): a WebSocket text
// frame (view::protocol::parse_client_text: subscribe / unsubscribe JSON), a binary frame
// (describe_refused_client_binary), and an HTTP GET's URL path (view::resolve_http_file: %XX
// decoding, the refusal of "..", ".", empty segments, backslashes and NULs, the longest
// mount prefix, the real-path check).
//
// Input: byte 0 picks the decoder (0 text frame, 1 binary frame, 2 URL path), the rest is the
// frame or the path. Allowed: what each documents (parse_client_text never throws; invalid
// requests carry an error). Checked: a resolved file lies inside its mount's directory (the
// secret beside the mounts, also behind a symlink in one, is never served), and an invalid
// request says why.
#include "fuzz_support.hpp"

#include <palpate/view/foxglove_protocol.hpp>
#include <palpate/view/http_files.hpp>

#include <filesystem>

namespace {
std::string g_www, g_three, g_outside;
std::vector<palpate::view::HttpMount> g_mounts;

void put(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // The view's layout: its page at /, three.js at /three (with Debian's build/ symlink), and a
  // secret beside the mounts that no URL may reach.
  const std::string root = std::filesystem::canonical(palpate::fuzz::scratch_dir()).string();
  g_www = root + "/www";
  g_three = root + "/three";
  g_outside = root + "/secret.txt";
  put(g_www + "/index.html", "<html></html>");
  put(g_www + "/app/view.js", "//");
  put(g_three + "/three.min.js", "//");
  put(g_outside, "secret");
  std::filesystem::create_directories(g_three + "/build");
  std::filesystem::create_symlink("../three.min.js", g_three + "/build/three.min.js");
  std::filesystem::create_symlink(g_outside, g_www + "/escape.txt");
  g_mounts = {{"/", g_www}, {"/three", g_three}};
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string rest(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    switch (data[0] % 3) {
      case 0: {
        const auto r = palpate::view::protocol::parse_client_text(rest);
        using Kind = palpate::view::protocol::ClientRequest::Kind;
        if (r.kind == Kind::invalid && r.error.empty()) palpate::fuzz::finding("an invalid request without an error");
        break;
      }
      case 1:
        palpate::view::protocol::describe_refused_client_binary(data + 1, size - 1);
        break;
      case 2: {
        const auto file = palpate::view::resolve_http_file(g_mounts, rest);
        if (file && file->rfind(g_www + "/", 0) != 0 && file->rfind(g_three + "/", 0) != 0)
          palpate::fuzz::finding("the URL path reached " + *file + ", outside every mount");
        break;
      }
    }
  } catch (...) {
    palpate::fuzz::unexpected_exception("the view's request decoders");
  }
  return 0;
}
