#include "palpate/view/http_files.hpp"

#include <sys/stat.h>

#include <climits>
#include <cstdlib>
#include <utility>

namespace palpate::view {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::optional<std::string> percent_decode(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      out.push_back(text[i]);
      continue;
    }
    if (i + 2 >= text.size()) return std::nullopt;
    const int high = hex_value(text[i + 1]), low = hex_value(text[i + 2]);
    if (high < 0 || low < 0) return std::nullopt;
    out.push_back(static_cast<char>(high * 16 + low));
    i += 2;
  }
  return out;
}

// Every segment between slashes must be a plain name.
bool segments_are_plain(const std::string& relative) {
  if (relative.find('\\') != std::string::npos || relative.find('\0') != std::string::npos) return false;
  size_t start = 0;
  while (start <= relative.size()) {
    size_t end = relative.find('/', start);
    if (end == std::string::npos) end = relative.size();
    const std::string segment = relative.substr(start, end - start);
    const bool last = end == relative.size();
    // An empty last segment is a trailing slash (→ index.html); empty inner ones are "//".
    if ((segment.empty() && !last) || segment == "." || segment == "..") return false;
    start = end + 1;
  }
  return true;
}

// The part of `path` below `prefix`, without its leading '/', if the prefix matches whole segments.
std::optional<std::string> below_prefix(std::string prefix, const std::string& path) {
  // "/three/" means "/three": a trailing slash in the owner's configuration must not
  // silently unmount the directory.
  while (prefix.size() > 1 && prefix.back() == '/') prefix.pop_back();
  if (prefix.empty() || prefix.front() != '/') return std::nullopt;
  if (prefix == "/") return path.substr(1);
  if (path.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  if (path.size() == prefix.size()) return std::string();
  if (path[prefix.size()] != '/') return std::nullopt;
  return path.substr(prefix.size() + 1);
}

std::optional<std::string> real_path(const std::string& path) {
  char buffer[PATH_MAX];
  if (::realpath(path.c_str(), buffer) == nullptr) return std::nullopt;
  return std::string(buffer);
}

}  // namespace

std::optional<std::string> resolve_http_file(const std::vector<HttpMount>& mounts, const std::string& url_path) {
  std::string path = url_path.substr(0, url_path.find_first_of("?#"));
  auto decoded = percent_decode(path);
  if (!decoded || decoded->empty() || decoded->front() != '/') return std::nullopt;

  const HttpMount* best = nullptr;
  std::string relative;
  for (const HttpMount& mount : mounts) {
    if (best != nullptr && mount.url_prefix.size() <= best->url_prefix.size()) continue;
    if (auto below = below_prefix(mount.url_prefix, *decoded)) {
      best = &mount;
      relative = *below;
    }
  }
  if (best == nullptr || !segments_are_plain(relative)) return std::nullopt;
  if (relative.empty() || relative.back() == '/') relative += "index.html";

  auto root = real_path(best->directory);
  if (!root) return std::nullopt;
  auto file = real_path(*root + "/" + relative);
  // Symlinks may point anywhere; what counts is where the file really is.
  if (!file || file->compare(0, root->size() + 1, *root + "/") != 0) return std::nullopt;
  struct stat info {};
  if (::stat(file->c_str(), &info) != 0 || !S_ISREG(info.st_mode)) return std::nullopt;
  return file;
}

std::string content_type_for(const std::string& file_name) {
  static const std::pair<const char*, const char*> kTypes[] = {
      {".html", "text/html; charset=utf-8"},  {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".png", "image/png"},                   {".json", "application/json"},
      {".svg", "image/svg+xml"},               {".txt", "text/plain; charset=utf-8"},
  };
  for (const auto& [extension, type] : kTypes) {
    const size_t length = std::char_traits<char>::length(extension);
    if (file_name.size() >= length && file_name.compare(file_name.size() - length, length, extension) == 0) {
      return type;
    }
  }
  return "application/octet-stream";
}

}  // namespace palpate::view
