#include "ipt/actuator/grbl_gantry.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>

namespace ipt::actuator {

namespace {
constexpr double kMmPerM = 1000.0;
}

GrblGantry::GrblGantry(GrblParams params) : p_(std::move(params)) {}

void GrblGantry::fault(long code, const std::string& text) {
  if (link_ != Link::kFault) spdlog::error("grbl: {}", text);
  link_ = Link::kFault;
  st_.phase = DriverPhase::kFault;
  st_.fault_code = code;
  st_.fault_text = text;
  st_.speed_m_s = 0;
  motion_active_ = false;
  homing_ = false;
  pending_.clear();
}

void GrblGantry::lose_port(const std::string& text, double now_s) {
  fault(0, text);
  port_.close();
  port_lost_ = true;
  reopen_at_s_ = now_s + p_.reconnect_period_s;
}

bool GrblGantry::write_raw(const std::string& bytes, double now_s) {
  if (port_.write(bytes)) return true;
  lose_port("serial write failed: " + port_.error(), now_s);
  return false;
}

bool GrblGantry::send_line(const std::string& line, Purpose purpose, double now_s) {
  spdlog::debug("grbl > {}", line);
  if (!write_raw(line + "\n", now_s)) return false;
  pending_.push_back({line, purpose, now_s});
  return true;
}

void GrblGantry::start(double now_s) {
  try {
    port_.open(p_.port, p_.baud);
  } catch (const std::exception& e) {
    lose_port(e.what(), now_s);
    return;
  }
  port_lost_ = false;
  link_ = Link::kClosed;
  spdlog::info("grbl: opened {} at {} baud", p_.port, p_.baud);
  port_.flush_input();  // a stale banner or replies from before we connected
  forget_controller_state();
  // Opening an Arduino's port pulses DTR and reboots the board (1-2 s bootloader): wait for that
  // banner instead of sending 0x18 into the bootloader, where it would race the reboot.
  link_ = Link::kAwaitBoot;
  banner_deadline_s_ = now_s + p_.boot_wait_s;
}

void GrblGantry::reset_status() {
  // The pose stays the last known one: a bring-up publishes no (0, 0).
  const double x = st_.x_m, y = st_.y_m;
  const auto rejections = st_.rejection_count;
  st_ = DriverStatus{};
  st_.x_m = x;
  st_.y_m = y;
  st_.rejection_count = rejections;
  st_.phase = DriverPhase::kUnknown;
}

// What the controller said before a reboot or reset no longer holds: replies in flight, motion,
// homing, and whether MPos can be trusted.
void GrblGantry::forget_controller_state() {
  rx_.clear();
  pending_.clear();
  status_outstanding_ = false;
  motion_active_ = false;
  homing_ = false;
  position_trusted_ = false;
  await_stated_pose_ = false;
  reset_status();
}

// Soft reset and the bring-up from the banner on.
void GrblGantry::begin_bringup(double now_s) {
  forget_controller_state();
  if (!write_raw(std::string(1, grbl::kSoftReset), now_s)) return;
  link_ = Link::kAwaitBanner;
  banner_deadline_s_ = now_s + p_.banner_timeout_s;
}

void GrblGantry::after_banner(double now_s) {
  settings_.clear();
  force_origin_ = false;
  // A banner means the controller has just (re)booted: what we sent before it, a `?` included,
  // went into the reboot and will never be answered (serial.c flushes its buffers on reset).
  pending_.clear();
  status_outstanding_ = false;
  link_ = Link::kAwaitInfo;
  send_line("$I", Purpose::kInfo, now_s);
}

bool GrblGantry::homing_pending() const {
  for (const Pending& p : pending_) {
    if (p.purpose == Purpose::kHome) return true;
  }
  return false;
}

bool GrblGantry::check_settings(std::string& why) {
  auto get = [&](int id, const char* what, double& out) {
    auto it = settings_.find(id);
    if (it == settings_.end()) {
      why = fmt::format("GRBL did not report ${} ({}) in $$", id, what);
      return false;
    }
    out = it->second;
    return true;
  };
  double inches = 0, soft = 0, homing = 0, dir_mask = 0, tx = 0, ty = 0;
  if (!get(13, "report inches", inches) || !get(20, "soft limits", soft) || !get(22, "homing cycle", homing) ||
      !get(23, "homing direction invert mask", dir_mask) || !get(130, "x max travel, mm", tx) ||
      !get(131, "y max travel, mm", ty)) {
    return false;
  }
  unit_mm_ = inches != 0 ? 25.4 : 1.0;
  if (inches != 0) spdlog::info("grbl: $13=1: reports are in inches, converted to mm");
  // The machine frame (limits.c, system.c): [-max, 0], or [0, max] for a $23-set axis when built
  // with HOMING_FORCE_SET_ORIGIN. gantry = machine + offset.
  const int mask = static_cast<int>(dir_mask);
  offset_mm_[0] = force_origin_ && (mask & 1) ? 0.0 : tx;
  offset_mm_[1] = force_origin_ && (mask & 2) ? 0.0 : ty;
  spdlog::info("grbl: machine frame x [{}, {}] y [{}, {}] mm ($23={}, {}HOMING_FORCE_SET_ORIGIN) -> gantry [0, {}] x [0, {}] mm",
               -offset_mm_[0], tx - offset_mm_[0], -offset_mm_[1], ty - offset_mm_[1], mask,
               force_origin_ ? "" : "no ", tx, ty);
  if (p_.startup == "home" && homing == 0) {
    why = "grbl.startup is home but GRBL $22=0 (homing cycle disabled): set $22=1 (and wire the limit switches)";
    return false;
  }
  const bool stated = p_.unlock_x_m >= 0 && p_.unlock_y_m >= 0;
  if (p_.startup != "home" && stated && soft != 0) {
    why = "grbl.unlock_x_m/unlock_y_m state the pose, but GRBL $20=1: its soft limits assume the homed frame "
          "and would refuse moves; set $20=0 or use grbl.startup: home";
    return false;
  }
  // Homing timeout: GRBL's own worst case (limits.c: search 1.5 x travel at $25, then pull-off at
  // $25, locate up to 5 x pull-off at $24, pull-off, 4 debounce delays; Z cycle, then X+Y).
  double seek = 0, feed = 0, debounce_ms = 0, pulloff = 0, tz = 0;
  if (homing != 0 && settings_.count(25) && settings_.count(24) && settings_.count(26) && settings_.count(27)) {
    get(25, "", seek);
    get(24, "", feed);
    get(26, "", debounce_ms);
    get(27, "", pulloff);
    tz = settings_.count(132) ? settings_.at(132) : 0.0;
    if (seek > 0 && feed > 0) {
      auto cycle = [&](double travel_mm) {
        return (1.5 * travel_mm + 2 * pulloff) / seek * 60.0 + 5 * pulloff / feed * 60.0 + 4 * debounce_ms / 1000.0;
      };
      const double worst = cycle(tz) + cycle(std::max(tx, ty));
      homing_timeout_eff_s_ = std::max(p_.homing_timeout_s, 1.2 * worst + 2.0);
      spdlog::info("grbl: homing may take up to {:.1f} s ($25={} mm/min, travel {} mm): $H timeout {:.1f} s", worst,
                   seek, std::max(tx, ty), homing_timeout_eff_s_);
    }
  }
  if (!p_.verify_settings) return true;
  auto need = [&](int id, double min_value, const char* what) {
    auto it = settings_.find(id);
    if (it == settings_.end()) {
      why = fmt::format("GRBL did not report ${} ({})", id, what);
      return false;
    }
    if (it->second + 1e-6 < min_value) {
      why = fmt::format("GRBL ${}={} ({}) is below the configured {}", id, it->second, what, min_value);
      return false;
    }
    return true;
  };
  return need(130, p_.workspace_x_m * kMmPerM, "x max travel, mm") &&
         need(131, p_.workspace_y_m * kMmPerM, "y max travel, mm") &&
         need(110, p_.max_speed_m_s * kMmPerM * 60.0, "x max rate, mm/min") &&
         need(111, p_.max_speed_m_s * kMmPerM * 60.0, "y max rate, mm/min");
}

void GrblGantry::after_settings(double now_s) {
  homing_timeout_eff_s_ = p_.homing_timeout_s;
  std::string why;
  if (!check_settings(why)) {
    fault(0, "GRBL settings do not fit the config: " + why);
    return;
  }
  link_ = Link::kAwaitStartup;
  if (p_.startup == "home") {
    homing_ = true;
    motion_active_ = true;
    motion_acked_ = false;
    st_.phase = DriverPhase::kHoming;
    send_line("$H", Purpose::kHome, now_s);
  } else if (p_.startup == "unlock") {
    send_line("$X", Purpose::kStartup, now_s);
  } else {
    after_unlock();
  }
}

// unlock/none: MPos means nothing after a power-up or DTR reset; trust a pose only if stated.
void GrblGantry::after_unlock() {
  link_ = Link::kReady;
  if (p_.unlock_x_m >= 0 && p_.unlock_y_m >= 0) {
    await_stated_pose_ = true;  // the next report ties MPos to the stated pose
    st_.phase = DriverPhase::kUnknown;
  } else {
    spdlog::warn("grbl: startup {} without unlock_x_m/unlock_y_m: position unknown until HOME", p_.startup);
    st_.phase = DriverPhase::kUnknown;
  }
}

DriverReply GrblGantry::move_to(double x_m, double y_m, double speed_m_s, double now_s) {
  if (link_ == Link::kFault) return DriverReply::refused("faulted: " + st_.fault_text);
  if (link_ != Link::kReady) return DriverReply::refused("GRBL not ready (bring-up in progress)");
  if (!position_trusted_) return DriverReply::refused("position unknown: HOME first");
  if (motion_active_) return DriverReply::refused("busy");
  // Machine coordinates (G53): no work offset can move the target.
  const std::string line = grbl::jog_command(x_m * kMmPerM - offset_mm_[0], y_m * kMmPerM - offset_mm_[1],
                                             speed_m_s * kMmPerM * 60.0);
  if (!send_line(line, Purpose::kJog, now_s)) return DriverReply::refused(st_.fault_text);
  motion_active_ = true;
  motion_acked_ = false;
  idle_reports_ = 0;
  target_x_m_ = x_m;
  target_y_m_ = y_m;
  st_.phase = DriverPhase::kMoving;
  return DriverReply::ok();
}

DriverReply GrblGantry::home(double now_s) {
  if (link_ == Link::kFault) return DriverReply::refused("faulted: " + st_.fault_text + " (send RESET)");
  if (link_ != Link::kReady) return DriverReply::refused("GRBL not ready (bring-up in progress)");
  if (motion_active_) return DriverReply::refused("busy");
  if (!send_line("$H", Purpose::kHome, now_s)) return DriverReply::refused(st_.fault_text);
  homing_ = true;
  motion_active_ = true;
  motion_acked_ = false;
  idle_reports_ = 0;
  st_.phase = DriverPhase::kHoming;
  return DriverReply::ok();
}

void GrblGantry::stop(double now_s) {
  if (!port_.is_open() || !motion_active_ || homing_) return;
  // Jog cancel (serial.c: acted on only in Jog state; protocol.c decelerates and flushes the jog
  // queue). Our only motions are jogs; a feed hold '!' at rest would leave GRBL in Hold.
  write_raw(std::string(1, grbl::kJogCancel), now_s);
}

DriverReply GrblGantry::reset(double now_s) {
  if (!port_.is_open()) {
    link_ = Link::kClosed;
    start(now_s);
    return link_ == Link::kFault ? DriverReply::refused(st_.fault_text) : DriverReply::ok();
  }
  begin_bringup(now_s);
  return link_ == Link::kFault ? DriverReply::refused(st_.fault_text) : DriverReply::ok();
}

void GrblGantry::on_ok_or_error(bool ok, int code, double now_s) {
  if (pending_.empty()) {
    spdlog::warn("grbl: {} without a pending line (ignored)", ok ? "ok" : fmt::format("error:{}", code));
    return;
  }
  const Pending p = pending_.front();
  pending_.pop_front();
  if (!ok) spdlog::warn("grbl: error:{} ({}) for '{}'", code, grbl::error_text(code), p.line);
  switch (p.purpose) {
    case Purpose::kInfo:
      // error:N for $I (an old or odd build) is not fatal: the build options stay unknown.
      if (!ok) spdlog::warn("grbl: $I refused; assuming no HOMING_FORCE_SET_ORIGIN");
      link_ = Link::kAwaitSettings;
      send_line("$$", Purpose::kSettings, now_s);
      return;
    case Purpose::kSettings:
      if (!ok) return fault(code, fmt::format("GRBL error:{} ({}) for $$", code, grbl::error_text(code)));
      after_settings(now_s);
      return;
    case Purpose::kStartup:
      if (!ok) return fault(code, fmt::format("GRBL error:{} ({}) for {}", code, grbl::error_text(code), p.line));
      after_unlock();
      return;
    case Purpose::kHome:
      if (!ok) return fault(code, fmt::format("GRBL error:{} ({}) for $H", code, grbl::error_text(code)));
      motion_acked_ = true;
      motion_ack_s_ = now_s;
      if (link_ == Link::kAwaitStartup) link_ = Link::kReady;
      position_trusted_ = true;
      return;
    case Purpose::kJog:
      if (!ok) {
        motion_active_ = false;
        st_.phase = DriverPhase::kIdle;
        ++st_.rejection_count;
        st_.last_rejection_code = code;
        st_.last_rejection_text = fmt::format("GRBL error:{} ({}) for '{}'", code, grbl::error_text(code), p.line);
        return;
      }
      motion_acked_ = true;
      motion_ack_s_ = now_s;
      return;
    case Purpose::kOther:
      return;
  }
}

void GrblGantry::handle_status(const grbl::StatusReport& r, double /*now_s*/) {
  if (r.has_wco) last_wco_mm_ = r.wco_mm;
  const auto mpos = grbl::machine_position_mm(r, last_wco_mm_);
  if (mpos && mpos->size() >= 2) {
    const double mx = (*mpos)[0] * unit_mm_, my = (*mpos)[1] * unit_mm_;
    if (await_stated_pose_ && link_ == Link::kReady && r.state == "Idle") {
      offset_mm_[0] = p_.unlock_x_m * kMmPerM - mx;
      offset_mm_[1] = p_.unlock_y_m * kMmPerM - my;
      await_stated_pose_ = false;
      position_trusted_ = true;
      if (!motion_active_) st_.phase = DriverPhase::kIdle;
      spdlog::info("grbl: stated pose ({}, {}) m at MPos ({:.3f}, {:.3f}) mm", p_.unlock_x_m, p_.unlock_y_m, mx, my);
    }
    // Only a trusted position is published (else the last known pose stays).
    if (position_trusted_) {
      st_.x_m = (mx + offset_mm_[0]) / kMmPerM;
      st_.y_m = (my + offset_mm_[1]) / kMmPerM;
    }
  }
  st_.speed_m_s = r.has_feed ? r.feed_mm_min * unit_mm_ / kMmPerM / 60.0 : 0.0;
  if (link_ == Link::kFault) return;
  if (r.state == "Alarm" && link_ == Link::kReady) {
    fault(0, "GRBL reports Alarm state (no ALARM line seen)");
    return;
  }
  if (!motion_active_) return;
  if (homing_ && r.state == "Home") st_.phase = DriverPhase::kHoming;
  // The motion is over once a report requested after the `ok` shows Idle: for a jog, Idle at the
  // target, or Idle twice in a row (a real GRBL may still say Idle for one poll before the jog's
  // cycle starts; a stop or a stall ends short of the target).
  if (!(motion_acked_ && status_sent_s_ >= motion_ack_s_)) return;
  if (r.state != "Idle") {
    idle_reports_ = 0;
    return;
  }
  ++idle_reports_;
  const bool at_target = std::hypot(st_.x_m - target_x_m_, st_.y_m - target_y_m_) <= p_.position_tolerance_m;
  if (homing_ || at_target || idle_reports_ >= 2) {
    motion_active_ = false;
    homing_ = false;
    st_.speed_m_s = 0;
    st_.phase = position_trusted_ ? DriverPhase::kIdle : DriverPhase::kUnknown;
  }
}

void GrblGantry::handle_line(const std::string& line, double now_s) {
  if (line.empty()) return;
  spdlog::trace("grbl < {}", line);
  if (auto version = grbl::parse_banner(line)) {
    if (link_ == Link::kAwaitBoot || link_ == Link::kAwaitBanner || link_ == Link::kAwaitInfo ||
        link_ == Link::kAwaitSettings) {
      // Before the startup command nothing has moved: a second banner (a DTR reset racing our
      // 0x18) just restarts the bring-up.
      if (link_ == Link::kAwaitInfo || link_ == Link::kAwaitSettings) spdlog::warn("grbl: second banner during bring-up; starting over");
      version_ = *version;
      spdlog::info("grbl: controller says '{}'", line);
      if (version_.rfind("1.1", 0) != 0) spdlog::warn("grbl: version {} is not 1.1; continuing", version_);
      after_banner(now_s);
    } else if (link_ == Link::kFault && st_.fault_code > 0) {
      // protocol.c: after ALARM:3 and ALARM:6-9 GRBL resets itself (ok + banner): the alarm is
      // what happened, keep its code and text.
      spdlog::warn("grbl: controller reset itself after ALARM:{} (kept as the fault)", st_.fault_code);
      position_trusted_ = false;
    } else {
      position_trusted_ = false;
      fault(0, "GRBL reset unexpectedly (banner seen while running): position lost");
    }
    return;
  }
  if (link_ == Link::kAwaitBanner || link_ == Link::kAwaitBoot) return;  // noise before the banner (e.g. ALARM:3 of our reset)
  if (line == "ok") return on_ok_or_error(true, 0, now_s);
  if (auto code = grbl::parse_error(line)) return on_ok_or_error(false, *code, now_s);
  if (auto code = grbl::parse_alarm(line)) {
    position_trusted_ = false;
    return fault(*code, fmt::format("GRBL ALARM:{}: {}", *code, grbl::alarm_text(*code)));
  }
  if (line.rfind("[OPT:", 0) == 0) {
    const std::string letters = line.substr(5, line.find(',') == std::string::npos ? std::string::npos : line.find(',') - 5);
    force_origin_ = letters.find('Z') != std::string::npos;
    return;
  }
  if (line == "[MSG:Reset to continue]") {
    spdlog::warn("grbl: critical alarm: GRBL answers nothing until a reset (send RESET)");
    return;
  }
  if (line.front() == '<') {
    status_outstanding_ = false;
    grbl::ParseResult res = grbl::parse_status(line);
    if (!res.report) {
      // One garbled report is not a fault; a lost link is caught by the status timeout.
      if (++bad_status_lines_ % 50 == 1) spdlog::warn("grbl: rejected status report ({} so far): {}", bad_status_lines_, res.error);
      return;
    }
    handle_status(*res.report, now_s);
    return;
  }
  if (auto s = grbl::parse_setting(line)) {
    settings_[s->first] = s->second;
    return;
  }
  spdlog::debug("grbl: message '{}'", line);
}

DriverStatus GrblGantry::update(double now_s) {
  const DriverStatus& s = poll(now_s);
  st_.starting = link_ == Link::kAwaitBoot || link_ == Link::kAwaitBanner || link_ == Link::kAwaitInfo ||
                 link_ == Link::kAwaitSettings || link_ == Link::kAwaitStartup;
  return s;
}

const DriverStatus& GrblGantry::poll(double now_s) {
  if (!port_.is_open()) {
    if (port_lost_ && p_.reconnect_period_s > 0 && now_s >= reopen_at_s_) start(now_s);
    return st_;
  }
  if (link_ == Link::kClosed) return st_;
  if (!port_.read_available(rx_, 0)) {
    lose_port(port_.error(), now_s);
    return st_;
  }
  std::size_t pos;
  while ((pos = rx_.find('\n')) != std::string::npos) {
    const std::string line = grbl::trim(std::string_view(rx_).substr(0, pos));
    rx_.erase(0, pos + 1);
    handle_line(line, now_s);
  }
  if (rx_.size() > 4096) rx_.clear();  // garbage without newlines
  if (link_ == Link::kFault) return st_;
  if (link_ == Link::kAwaitBoot) {
    if (now_s > banner_deadline_s_) {
      if (!p_.reset_on_connect) {
        fault(0, fmt::format("no GRBL banner on {} within {} s of opening it", p_.port, p_.boot_wait_s));
        return st_;
      }
      // No DTR reset (or it came before we opened): ask for a banner.
      if (!write_raw(std::string(1, grbl::kSoftReset), now_s)) return st_;
      link_ = Link::kAwaitBanner;
      banner_deadline_s_ = now_s + p_.banner_timeout_s;
    }
    return st_;
  }
  if (link_ == Link::kAwaitBanner) {
    if (now_s > banner_deadline_s_) {
      fault(0, fmt::format("no GRBL banner on {} within {} s", p_.port, p_.banner_timeout_s));
    }
    return st_;
  }
  // Lost replies.
  if (!pending_.empty()) {
    const Pending& p = pending_.front();
    const double limit = p.purpose == Purpose::kHome ? homing_timeout_eff_s_ : p_.reply_timeout_s;
    if (now_s - p.sent_s > limit) {
      fault(0, fmt::format("no reply to '{}' within {} s (lost reply)", p.line, limit));
      return st_;
    }
  }
  // Status polling and lost status reports. limits.c: GRBL answers no `?` during the homing cycle
  // (it answers one when the cycle ends): neither poll nor time out while $H is pending.
  if (homing_pending()) {
    status_sent_s_ = now_s;
    return st_;
  }
  if (status_outstanding_ && now_s - status_sent_s_ > p_.status_timeout_s) {
    fault(0, fmt::format("no status report within {} s (link lost)", p_.status_timeout_s));
    return st_;
  }
  if (!status_outstanding_ && now_s - last_status_query_s_ >= p_.status_period_s) {
    if (!write_raw(std::string(1, grbl::kStatusQuery), now_s)) return st_;
    status_outstanding_ = true;
    status_sent_s_ = now_s;
    last_status_query_s_ = now_s;
  }
  return st_;
}

}  // namespace ipt::actuator
