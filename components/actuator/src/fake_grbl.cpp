#include "ipt/actuator/fake_grbl.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>

namespace ipt::actuator {

config::Schema fake_grbl_schema() {
  FakeGrblParams d;
  config::Schema s;
  s.add_string("version", d.version, "Version in the banner 'Grbl <version> ['$' for help]'");
  s.add_double("banner_delay_s", d.banner_delay_s, 0.0, 60.0, "s", "Delay between a reset and its banner (wall time)");
  s.add_double("time_scale", d.time_scale, 0.1, 1000.0, "", "Machine time runs this many times faster than the wall clock (fast sims)");
  s.add_double("max_travel_x_mm", d.max_travel_x_mm, 1.0, 5000.0, "mm", "$130: x travel; machine space is [0, max_travel]");
  s.add_double("max_travel_y_mm", d.max_travel_y_mm, 1.0, 5000.0, "mm", "$131: y travel");
  s.add_double("max_rate_x_mm_min", d.max_rate_x_mm_min, 1.0, 100000.0, "mm/min", "$110: x max rate; faster jogs are slowed to it");
  s.add_double("max_rate_y_mm_min", d.max_rate_y_mm_min, 1.0, 100000.0, "mm/min", "$111: y max rate");
  s.add_double("acceleration_mm_s2", d.acceleration_mm_s2, 1.0, 10000.0, "mm/s^2", "$120/$121: acceleration");
  s.add_bool("homing_enabled", d.homing_enabled, "$22: boot in Alarm ('$H'|'$X' to unlock) and accept $H");
  s.add_bool("soft_limits", d.soft_limits, "$20: jogs beyond travel get error:15; off: the move hits the limit -> ALARM:1");
  s.add_double("homing_duration_s", d.homing_duration_s, 0.0, 600.0, "s", "Machine time of a $H cycle (ends at 0, 0)");
  s.add_double("start_x_mm", d.start_x_mm, 0.0, 5000.0, "mm", "Machine position at power-up");
  s.add_double("start_y_mm", d.start_y_mm, 0.0, 5000.0, "mm", "Machine position at power-up");
  s.add_bool("report_wpos", d.report_wpos, "$10=0: report WPos and WCO instead of MPos");
  s.add_double("wco_x_mm", d.wco_x_mm, -5000.0, 5000.0, "mm", "Work coordinate offset reported with WPos");
  s.add_double("wco_y_mm", d.wco_y_mm, -5000.0, 5000.0, "mm", "Work coordinate offset reported with WPos");
  s.add_bool("fs_first", d.fs_first, "Put the FS field before the position field in status reports");
  s.add_double("jog_start_delay_s", d.jog_start_delay_s, 0.0, 5.0, "s", "A jog reports Idle this long (wall time) after its ok before moving, like a real planner");
  s.add_int("faults.error_on_jog", d.error_on_jog, 0, 1000000, "", "Failure knob: the Nth jog is answered error:<error_code> (0 = never)");
  s.add_int("faults.error_code", d.error_code, 1, 99, "", "GRBL error code used by error_on_jog");
  s.add_int("faults.alarm_on_jog", d.alarm_on_jog, 0, 1000000, "", "Failure knob: the Nth jog raises ALARM:<alarm_code> half-way (0 = never)");
  s.add_int("faults.alarm_code", d.alarm_code, 1, 9, "", "GRBL alarm code used by alarm_on_jog");
  s.add_int("faults.drop_ok_on_jog", d.drop_ok_on_jog, 0, 1000000, "", "Failure knob: the Nth jog runs but its ok is lost (0 = never)");
  s.add_double("faults.silent_after_s", d.silent_after_s, -1.0, 1e6, "s", "Failure knob: stop answering anything after this wall time (-1 = never)");
  return s;
}

FakeGrblParams fake_grbl_params(const config::Config& c) {
  FakeGrblParams p;
  p.version = c.get_string("version");
  p.banner_delay_s = c.get_double("banner_delay_s");
  p.time_scale = c.get_double("time_scale");
  p.max_travel_x_mm = c.get_double("max_travel_x_mm");
  p.max_travel_y_mm = c.get_double("max_travel_y_mm");
  p.max_rate_x_mm_min = c.get_double("max_rate_x_mm_min");
  p.max_rate_y_mm_min = c.get_double("max_rate_y_mm_min");
  p.acceleration_mm_s2 = c.get_double("acceleration_mm_s2");
  p.homing_enabled = c.get_bool("homing_enabled");
  p.soft_limits = c.get_bool("soft_limits");
  p.homing_duration_s = c.get_double("homing_duration_s");
  p.start_x_mm = c.get_double("start_x_mm");
  p.start_y_mm = c.get_double("start_y_mm");
  p.report_wpos = c.get_bool("report_wpos");
  p.wco_x_mm = c.get_double("wco_x_mm");
  p.wco_y_mm = c.get_double("wco_y_mm");
  p.fs_first = c.get_bool("fs_first");
  p.jog_start_delay_s = c.get_double("jog_start_delay_s");
  p.error_on_jog = static_cast<int>(c.get_int("faults.error_on_jog"));
  p.error_code = static_cast<int>(c.get_int("faults.error_code"));
  p.alarm_on_jog = static_cast<int>(c.get_int("faults.alarm_on_jog"));
  p.alarm_code = static_cast<int>(c.get_int("faults.alarm_code"));
  p.drop_ok_on_jog = static_cast<int>(c.get_int("faults.drop_ok_on_jog"));
  p.silent_after_s = c.get_double("faults.silent_after_s");
  return p;
}

FakeGrbl::FakeGrbl(FakeGrblParams params) : p_(std::move(params)) {
  x_ = p_.start_x_mm;
  y_ = p_.start_y_mm;
  alarm_on_boot_ = p_.homing_enabled;
  boot_done_s_ = p_.banner_delay_s;
}

void FakeGrbl::soft_reset(double now_s) {
  if (moving_ || homing_) {
    tick(now_s);
    send("ALARM:3");
    alarm_on_boot_ = true;
  } else {
    alarm_on_boot_ = p_.homing_enabled || state_ == "Alarm";
  }
  moving_ = homing_ = false;
  booting_ = true;
  boot_done_s_ = now_s + p_.banner_delay_s;
  line_.clear();
}

void FakeGrbl::stop_motion(double now_s) {
  tick(now_s);
  moving_ = false;
  state_ = "Idle";
}

void FakeGrbl::receive(const std::string& bytes, double now_s) {
  if (started_s_ < 0) started_s_ = now_s;
  if (p_.silent_after_s >= 0 && now_s - started_s_ > p_.silent_after_s) return;
  for (char c : bytes) {
    // Realtime commands act immediately, even in the middle of a line.
    if (c == '?') {
      if (!booting_) out_ += status_report() + "\r\n";
      continue;
    }
    if (c == 0x18) {
      soft_reset(now_s);
      continue;
    }
    if (booting_) continue;  // the controller is rebooting: input is lost
    if (c == static_cast<char>(0x85) || c == '!') {
      if (moving_) stop_motion(now_s);  // GRBL 1.1: feed hold during a jog cancels it
      continue;
    }
    if (c == '~') continue;
    if (c == '\r') continue;
    if (c == '\n') {
      const std::string line = line_;
      line_.clear();
      handle_line(line, now_s);
      continue;
    }
    line_ += c;
    if (line_.size() > 80) {
      line_.clear();
      send("error:11");
    }
  }
}

void FakeGrbl::handle_line(const std::string& raw, double now_s) {
  std::string line;
  for (char c : raw) {
    if (c != ' ') line += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  if (line.empty()) return send("ok");
  if (line == "$$") {
    send(fmt::format("$0=10"));
    send(fmt::format("$10={}", p_.report_wpos ? 0 : 1));
    send(fmt::format("$20={}", p_.soft_limits ? 1 : 0));
    send(fmt::format("$22={}", p_.homing_enabled ? 1 : 0));
    send(fmt::format("$100=80.000"));
    send(fmt::format("$101=80.000"));
    send(fmt::format("$110={:.3f}", p_.max_rate_x_mm_min));
    send(fmt::format("$111={:.3f}", p_.max_rate_y_mm_min));
    send(fmt::format("$120={:.3f}", p_.acceleration_mm_s2));
    send(fmt::format("$121={:.3f}", p_.acceleration_mm_s2));
    send(fmt::format("$130={:.3f}", p_.max_travel_x_mm));
    send(fmt::format("$131={:.3f}", p_.max_travel_y_mm));
    return send("ok");
  }
  if (line == "$X") {
    if (state_ == "Alarm") {
      send("[MSG:Caution: Unlocked]");
      state_ = "Idle";
    }
    return send("ok");
  }
  if (line == "$H") {
    if (!p_.homing_enabled) return send("error:5");
    if (moving_) return send("error:8");
    homing_ = true;
    state_ = "Home";
    homing_end_ = machine_time(now_s) + p_.homing_duration_s;
    return;  // ok when the cycle ends
  }
  if (line == "$I") {
    send("[VER:" + p_.version + ".20190830:]");
    send("[OPT:V,15,128]");
    return send("ok");
  }
  if (line.rfind("$J=", 0) == 0) return handle_jog(line.substr(3), now_s);
  if (line[0] == '$') return send("error:3");
  if (state_ == "Alarm") return send("error:9");
  send("ok");  // other G-code: accepted, not simulated
}

void FakeGrbl::handle_jog(const std::string& body, double now_s) {
  if (state_ == "Alarm") return send("error:9");
  if (homing_) return send("error:8");
  ++jogs_;
  if (jogs_ == p_.error_on_jog) return send(fmt::format("error:{}", p_.error_code));
  bool absolute = false, have_f = false;
  double tx = x_, ty = y_, f = 0;
  bool have_x = false, have_y = false;
  std::size_t i = 0;
  while (i < body.size()) {
    const char letter = body[i++];
    std::size_t j = i;
    while (j < body.size() && (std::isdigit(static_cast<unsigned char>(body[j])) || body[j] == '.' ||
                               body[j] == '-' || body[j] == '+')) {
      ++j;
    }
    if (j == i) return send("error:2");
    const double v = std::atof(body.substr(i, j - i).c_str());
    i = j;
    switch (letter) {
      case 'G':
        if (v == 90) absolute = true;
        else if (v == 91) absolute = false;
        else if (v == 21) {}
        else return send("error:16");
        break;
      case 'X': tx = v; have_x = true; break;
      case 'Y': ty = v; have_y = true; break;
      case 'F': f = v; have_f = true; break;
      default: return send("error:16");
    }
  }
  if (!have_f || f <= 0) return send("error:22");
  if (!absolute) {
    tx = have_x ? x_ + tx : x_;
    ty = have_y ? y_ + ty : y_;
  }
  const bool outside = tx < 0 || ty < 0 || tx > p_.max_travel_x_mm || ty > p_.max_travel_y_mm;
  if (outside && p_.soft_limits) return send("error:15");
  if (moving_) return send("error:8");  // a queue of jogs is not simulated
  const double feed = std::min({f, p_.max_rate_x_mm_min, p_.max_rate_y_mm_min});
  move_ = LinearMove(x_, y_, tx, ty, feed / 60.0, p_.acceleration_mm_s2, machine_time(now_s + p_.jog_start_delay_s));
  moving_ = true;
  feed_mm_min_ = feed;
  jog_start_s_ = now_s + p_.jog_start_delay_s;
  state_ = p_.jog_start_delay_s > 0 ? "Idle" : "Jog";
  alarm_this_move_ = jogs_ == p_.alarm_on_jog;
  limit_this_move_ = outside;
  if (jogs_ != p_.drop_ok_on_jog) send("ok");
}

void FakeGrbl::tick(double now_s) {
  if (started_s_ < 0) started_s_ = now_s;
  if (p_.silent_after_s >= 0 && now_s - started_s_ > p_.silent_after_s) silent_ = true;
  if (booting_ && now_s >= boot_done_s_) {
    booting_ = false;
    send("");
    send("Grbl " + p_.version + " ['$' for help]");
    if (alarm_on_boot_) {
      state_ = "Alarm";
      send("[MSG:'$H'|'$X' to unlock]");
    } else {
      state_ = "Idle";
    }
  }
  const double t = machine_time(now_s);
  if (homing_ && t >= homing_end_) {
    homing_ = false;
    x_ = y_ = 0.0;
    state_ = "Idle";
    send("ok");
  }
  if (!moving_) return;
  if (now_s < jog_start_s_) return;  // planner latency: still Idle
  state_ = "Jog";
  double nx = 0, ny = 0;
  move_.position(t, nx, ny);
  const double frac = move_.length() > 0 ? move_.distance(t) / move_.length() : 1.0;
  if (alarm_this_move_ && frac >= 0.5) {
    x_ = nx;
    y_ = ny;
    moving_ = false;
    state_ = "Alarm";
    send(fmt::format("ALARM:{}", p_.alarm_code));
    return;
  }
  if (limit_this_move_ && (nx < 0 || ny < 0 || nx > p_.max_travel_x_mm || ny > p_.max_travel_y_mm)) {
    x_ = std::clamp(nx, 0.0, p_.max_travel_x_mm);
    y_ = std::clamp(ny, 0.0, p_.max_travel_y_mm);
    moving_ = false;
    state_ = "Alarm";
    send("ALARM:1");
    return;
  }
  x_ = nx;
  y_ = ny;
  if (move_.done(t)) {
    moving_ = false;
    state_ = "Idle";
  }
}

std::string FakeGrbl::status_report() {
  ++reports_;
  std::string pos;
  if (p_.report_wpos) {
    pos = fmt::format("WPos:{:.3f},{:.3f},0.000", x_ - p_.wco_x_mm, y_ - p_.wco_y_mm);
  } else {
    pos = fmt::format("MPos:{:.3f},{:.3f},0.000", x_, y_);
  }
  const std::string fs = fmt::format("FS:{:.0f},0", moving_ ? feed_mm_min_ : 0.0);
  std::string r = "<" + state_;
  r += p_.fs_first ? "|" + fs + "|" + pos : "|" + pos + "|" + fs;
  r += "|Bf:15,128";
  // Like GRBL, WCO only now and then (every 10th report, and the first).
  if (reports_ % 10 == 1) r += fmt::format("|WCO:{:.3f},{:.3f},0.000", p_.wco_x_mm, p_.wco_y_mm);
  return r + ">";
}

std::string FakeGrbl::take_output() {
  std::string o;
  o.swap(out_);
  if (silent_) o.clear();
  return o;
}

}  // namespace ipt::actuator
