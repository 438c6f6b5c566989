#include <palpate/framework/log.hpp>

#include <spdlog/sinks/stdout_sinks.h>

#include <cstdlib>
#include <mutex>
#include <stdexcept>

namespace palpate {
namespace {

spdlog::level::level_enum level_from_env() {
  const char* e = std::getenv("PALPATE_LOG_LEVEL");
  if (e == nullptr || *e == '\0') return spdlog::level::info;
  const std::string v = e;
  for (int l = spdlog::level::trace; l <= spdlog::level::off; ++l) {
    const auto level = static_cast<spdlog::level::level_enum>(l);
    const auto name = spdlog::level::to_string_view(level);
    if (v == std::string(name.data(), name.size())) return level;
  }
  throw std::runtime_error("PALPATE_LOG_LEVEL=" + v +
                           ": unknown level (trace, debug, info, warning, error, critical, off)");
}

}  // namespace

std::shared_ptr<spdlog::logger> logger(const std::string& name) {
  static std::mutex mutex;
  static const spdlog::level::level_enum level = level_from_env();
  std::lock_guard<std::mutex> lock(mutex);
  if (auto existing = spdlog::get(name)) return existing;
  // stderr, unbuffered per line, so a supervisor forwarding lines sees them at once.
  auto l = std::make_shared<spdlog::logger>(name, std::make_shared<spdlog::sinks::stderr_sink_mt>());
  l->set_pattern("[%l] [%n] %v");
  l->set_level(level);
  l->flush_on(spdlog::level::trace);
  spdlog::register_logger(l);
  return l;
}

}  // namespace palpate
