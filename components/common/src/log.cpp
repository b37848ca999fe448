#include "ipt/common/log.hpp"

#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

namespace ipt::log {
namespace {

// Writes "<priority>message" lines to stderr, the sd-daemon(3) convention journald understands.
class JournalSink : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    int prio = 6;
    switch (msg.level) {
      case spdlog::level::trace:
      case spdlog::level::debug: prio = 7; break;
      case spdlog::level::info: prio = 6; break;
      case spdlog::level::warn: prio = 4; break;
      case spdlog::level::err: prio = 3; break;
      case spdlog::level::critical: prio = 2; break;
      default: break;
    }
    spdlog::memory_buf_t formatted;
    formatter_->format(msg, formatted);
    std::fprintf(stderr, "<%d>%.*s", prio, static_cast<int>(formatted.size()), formatted.data());
  }
  void flush_() override { std::fflush(stderr); }
};

}  // namespace

spdlog::level::level_enum parse_level(const std::string& level) {
  static const char* names[] = {"trace", "debug", "info", "warn", "error", "critical", "off"};
  for (int i = 0; i < 7; ++i) {
    if (level == names[i]) return static_cast<spdlog::level::level_enum>(i);
  }
  throw std::invalid_argument("log level '" + level +
                              "': expected trace | debug | info | warn | error | critical | off");
}

void setup(const std::string& name, const std::string& level) {
  const auto lvl = parse_level(level);
  std::shared_ptr<spdlog::logger> logger;
  if (std::getenv("JOURNAL_STREAM") != nullptr) {
    auto sink = std::make_shared<JournalSink>();
    logger = std::make_shared<spdlog::logger>(name, sink);
    logger->set_pattern("%n: %v");
  } else {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    logger = std::make_shared<spdlog::logger>(name, sink);
    logger->set_pattern("%H:%M:%S.%e %^%-5l%$ %n: %v");
  }
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

}  // namespace ipt::log
