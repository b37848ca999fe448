// systemd service notifications (sd_notify) for Type=notify units: READY once set up, WATCHDOG
// while the main loop turns, STOPPING on the way out. Without systemd (no $NOTIFY_SOCKET) every
// call is a no-op, so executables call these unconditionally.
#pragma once

#include <chrono>
#include <string>

namespace ipt::service {

void notify_ready(const std::string& status = "");
void notify_stopping();
void notify_status(const std::string& status);

// Call from the main loop as often as it turns; pings the watchdog at half the period systemd
// asked for ($WATCHDOG_USEC, via sd_watchdog_enabled), so one late turn does not kill the unit.
class Watchdog {
 public:
  Watchdog();
  void kick();
  bool enabled() const { return period_.count() > 0; }
  std::chrono::microseconds period() const { return period_; }

 private:
  std::chrono::microseconds period_{0};
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace ipt::service
