#include "ipt/common/service.hpp"

#include <systemd/sd-daemon.h>

namespace ipt::service {

void notify_ready(const std::string& status) {
  const std::string msg = status.empty() ? "READY=1" : "READY=1\nSTATUS=" + status;
  sd_notify(0, msg.c_str());
}

void notify_stopping() { sd_notify(0, "STOPPING=1"); }

void notify_status(const std::string& status) { sd_notify(0, ("STATUS=" + status).c_str()); }

Watchdog::Watchdog() {
  uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) period_ = std::chrono::microseconds(usec);
}

void Watchdog::kick() {
  if (!enabled()) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < period_ / 2) return;
  last_ = now;
  sd_notify(0, "WATCHDOG=1");
}

}  // namespace ipt::service
