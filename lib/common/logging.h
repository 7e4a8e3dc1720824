// Logging: spdlog, one line per event to stderr, "[time] [level] [component] message".
#pragma once

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace rigrecon {

// Logger named `component` (created on first use), writing to stderr.
std::shared_ptr<spdlog::logger> GetLogger(const std::string& component);
// "trace", "debug", "info", "warn", "error", "off"; throws InputError on anything else.
void SetLogLevel(const std::string& level);

}  // namespace rigrecon
