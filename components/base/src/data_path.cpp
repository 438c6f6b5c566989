#include <palpate/base/data_path.hpp>

#include <dlfcn.h>
#include <sys/stat.h>

#include <climits>
#include <cstdlib>
#include <stdexcept>

namespace palpate {
namespace {

bool exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

std::string parent(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

std::string find_data_dir() {
  if (const char* env = std::getenv("PALPATE_DATA_DIR"); env && *env) {
    if (!exists(env)) throw std::runtime_error(std::string("PALPATE_DATA_DIR=") + env + " does not exist");
    return env;
  }
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&find_data_dir), &info) == 0 || info.dli_fname == nullptr)
    throw std::runtime_error("palpate data directory: cannot locate libpalpate_base (dladdr failed)");
  char real[PATH_MAX];
  if (::realpath(info.dli_fname, real) == nullptr)
    throw std::runtime_error(std::string("palpate data directory: cannot resolve ") + info.dli_fname);
  const std::string dir = parent(parent(real)) + "/share/palpate";
  if (!exists(dir))
    throw std::runtime_error("palpate data directory " + dir + " does not exist (set PALPATE_DATA_DIR)");
  return dir;
}

}  // namespace

const std::string& data_dir() {
  static const std::string dir = find_data_dir();
  return dir;
}

std::string resolve_data_path(const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  if (exists(path)) return path;
  return data_dir() + "/" + path;
}

}  // namespace palpate
