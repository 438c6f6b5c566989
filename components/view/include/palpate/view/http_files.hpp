// Static files over plain HTTP on the live view's port: URL path → file under a mounted
// directory, safely. Used by FoxgloveServer for GET requests that are not WebSocket upgrades.
//
// Rules (why: the server listens on a socket; no URL may reach a file outside the mounts):
//   - only the path is used (query and fragment are cut); %XX escapes are decoded first, so
//     "%2e%2e" is "..";
//   - a decoded path holding "..", ".", an empty segment inside, a backslash or a NUL byte
//     is refused, never normalised;
//   - the mount with the longest matching url_prefix wins (segment-wise: "/three" matches
//     "/three" and "/three/x", not "/threex"); no fallback to shorter prefixes;
//   - a path ending in "/" (or the prefix itself) means "index.html" in that directory;
//   - the file's real path (symlinks resolved) must be a regular file inside the mount
//     directory's real path; Debian's libjs-three links build/three.min.js → ../three.min.js,
//     which stays inside /usr/share/javascript/three/ and is served.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace palpate::view {

struct HttpMount {
  std::string url_prefix;  // "/" or "/three" ("/three/" is read as "/three"); must start with '/'
  std::string directory;   // a directory on disk; need not exist (then nothing under it is found)
};

// The real path of the file `url_path` names, or nullopt (→ 404).
std::optional<std::string> resolve_http_file(const std::vector<HttpMount>& mounts, const std::string& url_path);

// Content-Type for a file name by extension: html, js, mjs, css, png, json, svg, txt;
// others are application/octet-stream.
std::string content_type_for(const std::string& file_name);

}  // namespace palpate::view
