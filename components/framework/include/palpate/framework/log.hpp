// Logging: one spdlog logger per component instance and per program, every line carrying its
// name and level ("[warning] [collision] ..."); the launcher adds the process name in front.
// The level comes from PALPATE_LOG_LEVEL (trace, debug, info, warning, error, critical, off;
// default info). Not for the real-time loop: formatting allocates — loop code counts events
// and reports them in its ComponentStatus instead.
#pragma once

#include <spdlog/spdlog.h>

#include <memory>
#include <string>

namespace palpate {

/// The logger named `name`, made on first use (thread-safe). Throws std::runtime_error naming
/// PALPATE_LOG_LEVEL if it holds an unknown level.
std::shared_ptr<spdlog::logger> logger(const std::string& name);

}  // namespace palpate
