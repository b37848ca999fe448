// Logging for a terminal and for journald.
//
// Under systemd (JOURNAL_STREAM set) lines carry sd-daemon "<N>" priority prefixes and no colour
// or timestamp (journald adds its own); on a terminal they are coloured with a timestamp.
#pragma once

#include <spdlog/spdlog.h>

#include <string>

namespace ipt::log {

// Installs the default logger for component `name`; throws std::invalid_argument on a bad level.
void setup(const std::string& name, const std::string& level);

spdlog::level::level_enum parse_level(const std::string& level);

}  // namespace ipt::log
