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
  if (p_.reset_on_connect) port_.flush_input();
  begin_bringup(now_s);
}

void GrblGantry::begin_bringup(double now_s) {
  rx_.clear();
  pending_.clear();
  status_outstanding_ = false;
  motion_active_ = false;
  homing_ = false;
  position_trusted_ = false;
  st_ = DriverStatus{};
  st_.phase = DriverPhase::kUnknown;
  if (p_.reset_on_connect || link_ == Link::kFault || link_ == Link::kReady) {
    if (!write_raw(std::string(1, grbl::kSoftReset), now_s)) return;
  }
  link_ = Link::kAwaitBanner;
  banner_deadline_s_ = now_s + p_.banner_timeout_s;
}

void GrblGantry::after_banner(double now_s) {
  settings_.clear();
  if (p_.verify_settings) {
    link_ = Link::kAwaitSettings;
    send_line("$$", Purpose::kSettings, now_s);
  } else {
    after_settings(now_s);
  }
}

bool GrblGantry::check_settings(std::string& why) const {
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
  if (p_.verify_settings) {
    std::string why;
    if (!check_settings(why)) {
      fault(0, "travel settings do not match the config: " + why);
      return;
    }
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
    link_ = Link::kReady;
    position_trusted_ = true;
    st_.phase = DriverPhase::kIdle;
  }
}

DriverReply GrblGantry::move_to(double x_m, double y_m, double speed_m_s, double now_s) {
  if (link_ == Link::kFault) return DriverReply::refused("faulted: " + st_.fault_text);
  if (link_ != Link::kReady) return DriverReply::refused("GRBL not ready (bring-up in progress)");
  if (!position_trusted_) return DriverReply::refused("position unknown: HOME first");
  if (motion_active_) return DriverReply::refused("busy");
  const std::string line = grbl::jog_command(x_m * kMmPerM, y_m * kMmPerM, speed_m_s * kMmPerM * 60.0);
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
  // GRBL 1.1: jog cancel stops a jog and flushes the jog queue; for any other motion use feed hold.
  const char c = st_.phase == DriverPhase::kMoving ? grbl::kJogCancel : grbl::kFeedHold;
  write_raw(std::string(1, c), now_s);
}

DriverReply GrblGantry::reset(double now_s) {
  if (!port_.is_open()) {
    link_ = Link::kClosed;
    start(now_s);
    return link_ == Link::kFault ? DriverReply::refused(st_.fault_text) : DriverReply::ok();
  }
  link_ = Link::kReady;  // forces the soft reset in begin_bringup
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
    case Purpose::kSettings:
      if (!ok) return fault(code, fmt::format("GRBL error:{} ({}) for $$", code, grbl::error_text(code)));
      after_settings(now_s);
      return;
    case Purpose::kStartup:
      if (!ok) return fault(code, fmt::format("GRBL error:{} ({}) for {}", code, grbl::error_text(code), p.line));
      link_ = Link::kReady;
      position_trusted_ = true;  // the operator chose unlock: trust the reported machine position
      st_.phase = DriverPhase::kIdle;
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
    const double nx = (*mpos)[0] / kMmPerM, ny = (*mpos)[1] / kMmPerM;
    st_.x_m = nx;
    st_.y_m = ny;
  }
  st_.speed_m_s = r.has_feed ? r.feed_mm_min / kMmPerM / 60.0 : 0.0;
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
    if (link_ == Link::kAwaitBanner) {
      version_ = *version;
      spdlog::info("grbl: controller says '{}'", line);
      if (version_.rfind("1.1", 0) != 0) spdlog::warn("grbl: version {} is not 1.1; continuing", version_);
      after_banner(now_s);
    } else {
      fault(0, "GRBL reset unexpectedly (banner seen while running): position lost");
    }
    return;
  }
  if (link_ == Link::kAwaitBanner) return;  // noise before the banner (e.g. ALARM:3 of our reset)
  if (line == "ok") return on_ok_or_error(true, 0, now_s);
  if (auto code = grbl::parse_error(line)) return on_ok_or_error(false, *code, now_s);
  if (auto code = grbl::parse_alarm(line)) {
    return fault(*code, fmt::format("GRBL ALARM:{}: {}", *code, grbl::alarm_text(*code)));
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
  st_.starting = link_ == Link::kAwaitBanner || link_ == Link::kAwaitSettings || link_ == Link::kAwaitStartup;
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
  if (link_ == Link::kAwaitBanner) {
    if (now_s > banner_deadline_s_) {
      fault(0, fmt::format("no GRBL banner on {} within {} s", p_.port, p_.banner_timeout_s));
    }
    return st_;
  }
  // Lost replies.
  if (!pending_.empty()) {
    const Pending& p = pending_.front();
    const double limit = p.purpose == Purpose::kHome ? p_.homing_timeout_s : p_.reply_timeout_s;
    if (now_s - p.sent_s > limit) {
      fault(0, fmt::format("no reply to '{}' within {} s (lost reply)", p.line, limit));
      return st_;
    }
  }
  // Status polling and lost status reports.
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
