// ipt-fake-grbl's engine: see fake_grbl.hpp. Firmware references are to gnea/grbl v1.1h (grbl/*.c).
#include "ipt/actuator/fake_grbl.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <vector>

namespace ipt::actuator {

namespace {
constexpr double kMmPerInch = 25.4;
constexpr int kPlannerBlocks = 15;  // planner.h BLOCK_BUFFER_SIZE - 1, as Bf reports it when empty
constexpr int kRxBuffer = 128;      // serial.h RX_BUFFER_SIZE
constexpr std::size_t kLineBuffer = 80;  // protocol.h LINE_BUFFER_SIZE
constexpr double kSwitchPress_mm = 1e-3;
}  // namespace

config::Schema fake_grbl_schema() {
  FakeGrblParams d;
  config::Schema s;
  s.add_string("version", d.version, "Version in the banner 'Grbl <version> ['$' for help]'");
  s.add_double("boot_delay_s", d.boot_delay_s, 0.0, 60.0, "s", "Power-up or DTR reset to banner (wall time; an Arduino Uno's bootloader takes 1-2 s)");
  s.add_double("banner_delay_s", d.banner_delay_s, 0.0, 60.0, "s", "Soft reset (0x18) to banner (wall time)");
  s.add_bool("dtr_reset_on_open", d.dtr_reset_on_open, "Opening the pty resets the controller like an Arduino's DTR line (MPos back to 0, Alarm with $22=1)");
  s.add_double("time_scale", d.time_scale, 0.1, 1000.0, "", "Machine time runs this many times faster than the wall clock (fast sims)");
  s.add_double("max_travel_x_mm", d.max_travel_x_mm, 1.0, 5000.0, "mm", "$130: x travel = distance between the x limit switches");
  s.add_double("max_travel_y_mm", d.max_travel_y_mm, 1.0, 5000.0, "mm", "$131: y travel");
  s.add_double("max_travel_z_mm", d.max_travel_z_mm, 1.0, 5000.0, "mm", "$132: z travel (GRBL homes Z first)");
  s.add_double("max_rate_x_mm_min", d.max_rate_x_mm_min, 1.0, 100000.0, "mm/min", "$110: x max rate; faster jogs are slowed to it");
  s.add_double("max_rate_y_mm_min", d.max_rate_y_mm_min, 1.0, 100000.0, "mm/min", "$111: y max rate");
  s.add_double("acceleration_mm_s2", d.acceleration_mm_s2, 1.0, 10000.0, "mm/s^2", "$120/$121: acceleration");
  s.add_bool("homing_enabled", d.homing_enabled, "$22: $H allowed; boot into Alarm at power-up ('$H'|'$X' to unlock)");
  s.add_bool("soft_limits", d.soft_limits, "$20: jogs outside the machine space get error:15 (needs $22)");
  s.add_bool("hard_limits", d.hard_limits, "$21: a move onto a limit switch raises ALARM:1; off: the axis stalls at the frame end and loses steps");
  s.add_int("homing_dir_mask", d.homing_dir_mask, 0, 7, "", "$23: bit set = that axis (x=1, y=2, z=4) homes towards its min-end switch");
  s.add_bool("force_set_origin", d.force_set_origin, "Build option HOMING_FORCE_SET_ORIGIN ([OPT:Z]): homing sets MPos 0 instead of -pulloff / -max_travel+pulloff");
  s.add_double("homing_feed_mm_min", d.homing_feed_mm_min, 1.0, 100000.0, "mm/min", "$24: homing locate rate");
  s.add_double("homing_seek_mm_min", d.homing_seek_mm_min, 1.0, 100000.0, "mm/min", "$25: homing search rate");
  s.add_int("homing_debounce_ms", d.homing_debounce_ms, 0, 65000, "ms", "$26: homing switch debounce delay");
  s.add_double("homing_pulloff_mm", d.homing_pulloff_mm, 0.0, 100.0, "mm", "$27: homing pull-off distance");
  s.add_bool("z_limit_switch", d.z_limit_switch, "A Z limit switch is wired; false: the Z-first homing cycle ends in ALARM:9");
  s.add_double("start_x_mm", d.start_x_mm, 0.0, 5000.0, "mm", "Physical x at launch, from the min-end switch (MPos reads 0 there after power-up)");
  s.add_double("start_y_mm", d.start_y_mm, 0.0, 5000.0, "mm", "Physical y at launch, from the min-end switch");
  s.add_double("start_z_mm", d.start_z_mm, 0.0, 5000.0, "mm", "Physical z at launch, from the min-end switch");
  s.add_bool("report_wpos", d.report_wpos, "$10 bit 0 clear: report WPos instead of MPos");
  s.add_bool("report_buffer", d.report_buffer, "$10 bit 1: report the Bf (planner, rx buffer) field");
  s.add_bool("report_inches", d.report_inches, "$13=1: positions in inches, rates in in/min");
  s.add_double("wco_x_mm", d.wco_x_mm, -5000.0, 5000.0, "mm", "G54 x offset stored in EEPROM (G90 jogs and WPos use it)");
  s.add_double("wco_y_mm", d.wco_y_mm, -5000.0, 5000.0, "mm", "G54 y offset stored in EEPROM");
  s.add_bool("fs_first", d.fs_first, "Test knob: FS before the position field (real GRBL never does; field order must not matter)");
  s.add_double("jog_start_delay_s", d.jog_start_delay_s, 0.0, 5.0, "s", "A jog reports Idle this long (wall time) after its ok before moving, like a real planner");
  s.add_int("faults.error_on_jog", d.error_on_jog, 0, 1000000, "", "Failure knob: the Nth jog is answered error:<error_code> (0 = never)");
  s.add_int("faults.error_code", d.error_code, 1, 99, "", "GRBL error code used by error_on_jog");
  s.add_int("faults.alarm_on_jog", d.alarm_on_jog, 0, 1000000, "", "Failure knob: the Nth jog raises ALARM:<alarm_code> half-way (0 = never)");
  s.add_int("faults.alarm_code", d.alarm_code, 1, 2, "", "GRBL alarm used by alarm_on_jog: 1 hard limit, 2 soft limit (both critical)");
  s.add_int("faults.drop_ok_on_jog", d.drop_ok_on_jog, 0, 1000000, "", "Failure knob: the Nth jog runs but its ok is lost (0 = never)");
  s.add_double("faults.silent_after_s", d.silent_after_s, -1.0, 1e6, "s", "Failure knob: stop answering anything after this wall time (-1 = never)");
  s.add_bool("faults.brownout_on_first_byte", d.brownout_on_first_byte,
             "Failure knob: the first byte after the first banner reboots the board (a brown-out as the motor supply comes up): "
             "that write is lost and a second banner follows boot_delay_s later");
  return s;
}

FakeGrblParams fake_grbl_params(const config::Config& c) {
  FakeGrblParams p;
  p.version = c.get_string("version");
  p.boot_delay_s = c.get_double("boot_delay_s");
  p.banner_delay_s = c.get_double("banner_delay_s");
  p.dtr_reset_on_open = c.get_bool("dtr_reset_on_open");
  p.time_scale = c.get_double("time_scale");
  p.max_travel_x_mm = c.get_double("max_travel_x_mm");
  p.max_travel_y_mm = c.get_double("max_travel_y_mm");
  p.max_travel_z_mm = c.get_double("max_travel_z_mm");
  p.max_rate_x_mm_min = c.get_double("max_rate_x_mm_min");
  p.max_rate_y_mm_min = c.get_double("max_rate_y_mm_min");
  p.acceleration_mm_s2 = c.get_double("acceleration_mm_s2");
  p.homing_enabled = c.get_bool("homing_enabled");
  p.soft_limits = c.get_bool("soft_limits");
  p.hard_limits = c.get_bool("hard_limits");
  p.homing_dir_mask = static_cast<int>(c.get_int("homing_dir_mask"));
  p.force_set_origin = c.get_bool("force_set_origin");
  p.homing_feed_mm_min = c.get_double("homing_feed_mm_min");
  p.homing_seek_mm_min = c.get_double("homing_seek_mm_min");
  p.homing_debounce_ms = static_cast<int>(c.get_int("homing_debounce_ms"));
  p.homing_pulloff_mm = c.get_double("homing_pulloff_mm");
  p.z_limit_switch = c.get_bool("z_limit_switch");
  p.start_x_mm = c.get_double("start_x_mm");
  p.start_y_mm = c.get_double("start_y_mm");
  p.start_z_mm = c.get_double("start_z_mm");
  p.report_wpos = c.get_bool("report_wpos");
  p.report_buffer = c.get_bool("report_buffer");
  p.report_inches = c.get_bool("report_inches");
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
  p.brownout_on_first_byte = c.get_bool("faults.brownout_on_first_byte");
  if (p.soft_limits && !p.homing_enabled) {
    throw config::ConfigError("soft_limits (GRBL $20=1) needs homing_enabled ($22=1): GRBL refuses it with error:10");
  }
  for (int i = 0; i < 3; ++i) {
    const double start = i == 0 ? p.start_x_mm : i == 1 ? p.start_y_mm : p.start_z_mm;
    const double trav = i == 0 ? p.max_travel_x_mm : i == 1 ? p.max_travel_y_mm : p.max_travel_z_mm;
    if (start > trav) {
      throw config::ConfigError(fmt::format("start_{}_mm = {} lies beyond max_travel_{}_mm = {} (the far limit switch)",
                                            "xyz"[i], start, "xyz"[i], trav));
    }
  }
  return p;
}

FakeGrbl::FakeGrbl(FakeGrblParams params) : p_(std::move(params)) {
  q_ = {p_.start_x_mm, p_.start_y_mm, p_.start_z_mm};
  g54_ = {p_.wco_x_mm, p_.wco_y_mm};
}

std::string FakeGrbl::state() const {
  if (!powered_ || booting_) return "Boot";
  switch (st_) {
    case St::kIdle: return "Idle";
    case St::kJog: return "Jog";
    case St::kHome: return "Home";
    case St::kAlarm: return "Alarm";
    case St::kHold: return "Hold:0";
  }
  return "?";
}

// main.c: at power-up sys_position is cleared and, with HOMING_INIT_LOCK and $22=1, the state is
// Alarm. A DTR reset of an Arduino is a hardware reset: the same.
void FakeGrbl::power_up(double now_s) {
  powered_ = true;
  mpos_ = {0.0, 0.0, 0.0};
  g92_ = {0.0, 0.0};
  planned_ = {0.0, 0.0};
  st_ = p_.homing_enabled ? St::kAlarm : St::kIdle;
  critical_ = moving_ = decel_ = status_deferred_ = false;
  queue_.clear();
  line_.clear();
  held_input_.clear();
  out_.clear();  // whatever the old firmware had not sent yet is lost with it
  wco_counter_ = ovr_counter_ = 0;
  booting_ = true;
  boot_done_s_ = now_s + p_.boot_delay_s;
}

void FakeGrbl::send_banner() {
  // report.c report_init_message: "\r\nGrbl 1.1h ['$' for help]\r\n"; protocol.c
  // protocol_main_loop: the alarm-lock message when the state is Alarm.
  ++banners_sent_;
  send("");
  send("Grbl " + p_.version + " ['$' for help]");
  if (st_ == St::kAlarm) send("[MSG:'$H'|'$X' to unlock]");
}

// motion_control.c mc_reset + protocol.c: a reset in motion is ALARM:3 (ALARM:6 while homing, and
// $H's system_execute_line still returns ok); the main loop re-initialises (G92 cleared, EEPROM
// G54 kept, sys_position kept) and comes up in Alarm only if it was in Alarm (main.c prior_state).
void FakeGrbl::soft_reset(double now_s) {
  if (booting_) return;  // the board is (re)booting: the byte is lost
  tick(now_s);
  if (booting_) return;
  if (critical_) {
    critical_ = false;  // state stays Alarm
  } else if (st_ == St::kHome) {
    send("ALARM:6");
    send("ok");
    st_ = St::kAlarm;
  } else if (jogging()) {
    send("ALARM:3");
    st_ = St::kAlarm;
  } else if (st_ == St::kHold) {
    st_ = St::kIdle;
  }
  moving_ = decel_ = status_deferred_ = false;
  queue_.clear();
  held_input_.clear();
  line_.clear();
  g92_ = {0.0, 0.0};
  planned_ = {mpos_[0], mpos_[1]};
  wco_counter_ = ovr_counter_ = 0;
  booting_ = true;
  boot_done_s_ = now_s + p_.banner_delay_s;
}

// protocol.c protocol_exec_rt_system: ALARM:1 (hard limit) and ALARM:2 (soft limit) are critical:
// "[MSG:Reset to continue]", then a loop that only a reset leaves.
void FakeGrbl::critical_alarm(int code) {
  moving_ = decel_ = false;
  queue_.clear();
  st_ = St::kAlarm;
  send(fmt::format("ALARM:{}", code));
  send("[MSG:Reset to continue]");
  critical_ = true;
}

void FakeGrbl::receive(const std::string& bytes, double now_s) {
  if (!powered_) power_up(now_s);
  if (started_s_ < 0) started_s_ = now_s;
  if (p_.silent_after_s >= 0 && now_s - started_s_ > p_.silent_after_s) return;
  for (char c : bytes) {
    const auto u = static_cast<unsigned char>(c);
    if (p_.brownout_on_first_byte && !browned_out_ && banners_sent_ > 0 && !booting_) {
      browned_out_ = true;  // a hardware reset: this byte and the rest of the write are lost
      power_up(now_s);
      continue;
    }
    // serial.c ISR(SERIAL_RX): realtime bytes are picked off the stream, even inside a line.
    if (c == 0x18) {
      soft_reset(now_s);
      continue;
    }
    if (booting_ || critical_) continue;  // rebooting, or the critical-alarm loop: nothing else is heard
    if (c == '?') {
      if (st_ == St::kHome) {
        status_deferred_ = true;  // limits.c: the homing loop runs no realtime reports
      } else {
        tick(now_s);
        out_ += status_report() + "\r\n";
      }
      continue;
    }
    if (c == '!' || u == 0x85 || c == '~') {
      if (st_ == St::kHome) continue;  // only a reset interrupts homing (limits.c)
      if (c == '~') {
        if (st_ == St::kHold) st_ = St::kIdle;
      } else if (jogging()) {
        cancel_jog(now_s);  // protocol.c: any hold during a jog is a jog cancel
      } else if (c == '!' && st_ == St::kIdle) {
        st_ = St::kHold;  // feed hold at rest: Hold:0 until cycle start
      }  // 0x85 outside Jog: ignored (serial.c)
      continue;
    }
    if (u > 0x7F) continue;  // other extended realtime commands: not modelled, never in a line
    if (st_ == St::kHome) {
      held_input_ += c;  // stays in the serial buffer until the cycle ends
      continue;
    }
    if (c == '\n' || c == '\r') {  // protocol.c: either ends a line ("\r\n" is two lines)
      std::string line;
      line.swap(line_);
      if (line.size() > kLineBuffer) {
        send("error:11");
      } else {
        handle_line(line, now_s);
      }
      continue;
    }
    if (u <= ' ') continue;  // whitespace and control characters are dropped
    if (line_.size() <= kLineBuffer) line_ += static_cast<char>(std::toupper(u));
  }
}

void FakeGrbl::handle_line(const std::string& raw, double now_s) {
  // Comments: '(' .. ')' and ';' to the end of the line are dropped (protocol.c).
  std::string line;
  bool paren = false, semi = false;
  for (char c : raw) {
    if (semi) break;
    if (paren) {
      if (c == ')') paren = false;
      continue;
    }
    if (c == '(') paren = true;
    else if (c == ';') semi = true;
    else line += c;
  }
  if (line.empty()) return send("ok");
  if (line[0] == '$') {
    // system.c system_execute_line.
    if (line.size() >= 2 && line[1] == 'J') {
      if (st_ != St::kIdle && st_ != St::kJog) return send("error:8");
      if (line.size() < 3 || line[2] != '=') return send("error:3");
      return handle_jog(line.substr(3), now_s);
    }
    if (line == "$") {
      send("[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]");
      return send("ok");
    }
    if (line == "$$") {
      if (st_ == St::kHold) return send("error:8");
      const int mask10 = (p_.report_wpos ? 0 : 1) | (p_.report_buffer ? 2 : 0);
      send("$0=10");
      send("$1=25");
      send("$2=0");
      send("$3=0");
      send("$4=0");
      send("$5=0");
      send("$6=0");
      send(fmt::format("$10={}", mask10));
      send("$11=0.010");
      send("$12=0.002");
      send(fmt::format("$13={}", p_.report_inches ? 1 : 0));
      send(fmt::format("$20={}", p_.soft_limits ? 1 : 0));
      send(fmt::format("$21={}", p_.hard_limits ? 1 : 0));
      send(fmt::format("$22={}", p_.homing_enabled ? 1 : 0));
      send(fmt::format("$23={}", p_.homing_dir_mask));
      send(fmt::format("$24={:.3f}", p_.homing_feed_mm_min));
      send(fmt::format("$25={:.3f}", p_.homing_seek_mm_min));
      send(fmt::format("$26={}", p_.homing_debounce_ms));
      send(fmt::format("$27={:.3f}", p_.homing_pulloff_mm));
      send("$30=1000");
      send("$31=0");
      send("$32=0");
      send("$100=80.000");
      send("$101=80.000");
      send("$102=400.000");
      send(fmt::format("$110={:.3f}", p_.max_rate_x_mm_min));
      send(fmt::format("$111={:.3f}", p_.max_rate_y_mm_min));
      send("$112=500.000");
      send(fmt::format("$120={:.3f}", p_.acceleration_mm_s2));
      send(fmt::format("$121={:.3f}", p_.acceleration_mm_s2));
      send("$122=10.000");
      send(fmt::format("$130={:.3f}", p_.max_travel_x_mm));
      send(fmt::format("$131={:.3f}", p_.max_travel_y_mm));
      send(fmt::format("$132={:.3f}", p_.max_travel_z_mm));
      return send("ok");
    }
    if (line == "$G") {
      send("[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]");
      return send("ok");
    }
    if (line == "$X") {
      if (st_ == St::kAlarm) {
        send("[MSG:Caution: Unlocked]");
        st_ = St::kIdle;
      }
      return send("ok");
    }
    // Everything else needs Idle or Alarm.
    if (st_ != St::kIdle && st_ != St::kAlarm) return send("error:8");
    if (line == "$#") {
      send("[G54:" + axes(g54_[0], g54_[1], 0) + "]");
      for (int n = 55; n <= 59; ++n) send(fmt::format("[G{}:", n) + axes(0, 0, 0) + "]");
      send("[G28:" + axes(0, 0, 0) + "]");
      send("[G30:" + axes(0, 0, 0) + "]");
      send("[G92:" + axes(g92_[0], g92_[1], 0) + "]");
      send("[TLO:0.000]");
      send("[PRB:" + axes(0, 0, 0) + ":0]");
      return send("ok");
    }
    if (line == "$H") {
      if (!p_.homing_enabled) return send("error:5");
      return start_homing(now_s);  // ok when the cycle ends
    }
    if (line == "$I") {
      send("[VER:" + p_.version + ".20190830:]");
      send(std::string("[OPT:V") + (p_.force_set_origin ? "Z" : "") + fmt::format(",{},{}]", kPlannerBlocks, kRxBuffer));
      return send("ok");
    }
    if (line == "$N") {
      send("$N0=");
      send("$N1=");
      return send("ok");
    }
    return handle_setting(line);
  }
  // protocol.c: G-code is locked out in Alarm and Jog states.
  if (st_ == St::kAlarm || st_ == St::kJog) return send("error:9");
  handle_gcode(line);
}

// settings.c settings_store_global_setting, for the settings the fake models.
void FakeGrbl::handle_setting(const std::string& line) {
  const std::size_t eq = line.find('=');
  if (eq == std::string::npos || eq < 2) return send("error:3");
  char* end = nullptr;
  const double id_d = std::strtod(line.c_str() + 1, &end);
  if (end != line.c_str() + eq) return send("error:2");
  const std::string vs = line.substr(eq + 1);
  const double v = std::strtod(vs.c_str(), &end);
  if (vs.empty() || *end != '\0') return send("error:2");
  if (v < 0) return send("error:4");
  const int id = static_cast<int>(id_d);
  const int iv = static_cast<int>(std::trunc(v));
  switch (id) {
    case 10: p_.report_wpos = !(iv & 1); p_.report_buffer = (iv & 2) != 0; break;
    case 13: p_.report_inches = iv != 0; wco_counter_ = 0; break;
    case 20:
      if (iv && !p_.homing_enabled) return send("error:10");
      p_.soft_limits = iv != 0;
      break;
    case 21: p_.hard_limits = iv != 0; break;
    case 22: p_.homing_enabled = iv != 0; break;
    case 23: p_.homing_dir_mask = iv & 7; break;
    case 24: p_.homing_feed_mm_min = v; break;
    case 25: p_.homing_seek_mm_min = v; break;
    case 26: p_.homing_debounce_ms = iv; break;
    case 27: p_.homing_pulloff_mm = v; break;
    case 110: p_.max_rate_x_mm_min = v; break;
    case 111: p_.max_rate_y_mm_min = v; break;
    case 120: case 121: p_.acceleration_mm_s2 = v; break;
    case 130: p_.max_travel_x_mm = v; break;
    case 131: p_.max_travel_y_mm = v; break;
    case 132: p_.max_travel_z_mm = v; break;
    case 0: case 1: case 2: case 3: case 4: case 5: case 6: case 11: case 12: case 30: case 31: case 32:
    case 100: case 101: case 102: case 112: case 122:
      break;  // real settings the fake does not model: stored and ignored
    default: return send("error:3");
  }
  send("ok");
}

// gcode.c: the work offsets (G10 L2/L20, G92, G92.1) that WCO, WPos and G90 jogs use. Motion by
// G-code is not simulated (the driver only jogs): such lines get error:20.
void FakeGrbl::handle_gcode(const std::string& line) {
  std::vector<std::pair<char, double>> words;
  std::size_t i = 0;
  while (i < line.size()) {
    const char letter = line[i++];
    if (letter < 'A' || letter > 'Z') return send("error:1");
    char* end = nullptr;
    const double v = std::strtod(line.c_str() + i, &end);
    if (end == line.c_str() + i) return send("error:2");
    i = static_cast<std::size_t>(end - line.c_str());
    words.emplace_back(letter, v);
  }
  bool g10 = false, g92 = false, g92_1 = false;
  int l = -1, p = 1;
  bool have_x = false, have_y = false;
  double x = 0, y = 0;
  for (const auto& [letter, v] : words) {
    if (letter == 'G') {
      if (v == 10) g10 = true;
      else if (v == 92) g92 = true;
      else if (std::fabs(v - 92.1) < 1e-6) g92_1 = true;
      else if (v == 17 || v == 21 || v == 54 || v == 90 || v == 91 || v == 94) {}
      else return send("error:20");
    } else if (letter == 'M') {
      if (v != 5 && v != 9) return send("error:20");
    } else if (letter == 'L') l = static_cast<int>(v);
    else if (letter == 'P') p = static_cast<int>(v);
    else if (letter == 'X') { x = v; have_x = true; }
    else if (letter == 'Y') { y = v; have_y = true; }
    else if (letter == 'Z') {}
    else return send("error:20");
  }
  if (g10) {
    if (l != 2 && l != 20) return send("error:20");
    if (p != 0 && p != 1) return send("error:20");  // only G54 is modelled
    if (!have_x && !have_y) return send("error:26");
    if (have_x) g54_[0] = l == 2 ? x : planned_[0] - g92_[0] - x;
    if (have_y) g54_[1] = l == 2 ? y : planned_[1] - g92_[1] - y;
    wco_counter_ = 0;
  } else if (g92) {
    if (!have_x && !have_y) return send("error:26");
    if (have_x) g92_[0] = planned_[0] - g54_[0] - x;
    if (have_y) g92_[1] = planned_[1] - g54_[1] - y;
    wco_counter_ = 0;
  } else if (g92_1) {
    g92_ = {0.0, 0.0};
    wco_counter_ = 0;
  } else if (have_x || have_y) {
    return send("error:20");  // a motion: not simulated
  }
  send("ok");
}

// gcode.c (the $J= branch) and jog.c jog_execute.
void FakeGrbl::handle_jog(const std::string& body, double now_s) {
  ++jogs_;
  if (jogs_ == p_.error_on_jog) return send(fmt::format("error:{}", p_.error_code));
  bool g53 = false, incremental = false, inches = false, have_f = false, have_x = false, have_y = false;
  double vx = 0, vy = 0, f = 0;
  std::size_t i = 0;
  while (i < body.size()) {
    const char letter = body[i++];
    char* end = nullptr;
    const double v = std::strtod(body.c_str() + i, &end);
    if (end == body.c_str() + i) return send("error:2");
    i = static_cast<std::size_t>(end - body.c_str());
    switch (letter) {
      case 'G':
        if (v == 53) g53 = true;
        else if (v == 90) incremental = false;
        else if (v == 91) incremental = true;
        else if (v == 20) inches = true;
        else if (v == 21) inches = false;
        else return send("error:16");  // only distance, units and G53 are allowed in a jog
        break;
      case 'X': vx = v; have_x = true; break;
      case 'Y': vy = v; have_y = true; break;
      case 'F': f = v; have_f = true; break;
      case 'N': break;
      case 'Z': return send("error:20");  // fake: Z jogs are not simulated (a gantry has none)
      default: return send("error:16");
    }
  }
  if (!have_f) return send("error:22");
  if (f <= 0) return send("error:22");
  const double k = inches ? kMmPerInch : 1.0;
  vx *= k;
  vy *= k;
  f *= k;
  // The target in machine coordinates: G53 as given, G90 plus the work offset (G54 + G92), G91
  // from the parser position (the end of what is already queued).
  double tx = planned_[0], ty = planned_[1];
  if (have_x) tx = g53 ? vx : incremental ? planned_[0] + vx : vx + g54_[0] + g92_[0];
  if (have_y) ty = g53 ? vy : incremental ? planned_[1] + vy : vy + g54_[1] + g92_[1];
  if (p_.soft_limits && outside_soft_limits(tx, ty, mpos_[2])) return send("error:15");
  const double feed = std::min({f, p_.max_rate_x_mm_min, p_.max_rate_y_mm_min});
  queue_.push_back({tx, ty, feed, jogs_ == p_.alarm_on_jog});
  planned_ = {tx, ty};
  if (!jogging()) {
    jog_start_s_ = now_s + p_.jog_start_delay_s;
    start_next_jog(machine_time(jog_start_s_));
    if (p_.jog_start_delay_s > 0) st_ = St::kIdle;  // reported Idle until the planner starts
  }
  if (jogs_ != p_.drop_ok_on_jog) send("ok");
}

void FakeGrbl::start_next_jog(double t_machine) {
  const Jog j = queue_.front();
  queue_.pop_front();
  move_ = LinearMove(mpos_[0], mpos_[1], j.x, j.y, j.feed_mm_min / 60.0, p_.acceleration_mm_s2, t_machine);
  move_feed_mm_min_ = j.feed_mm_min;
  move_t0_ = t_machine;
  alarm_this_move_ = j.alarm;
  moving_ = true;
  st_ = St::kJog;
}

// protocol.c: a jog cancel decelerates at the configured acceleration, flushes the planner and
// syncs the parser position to where the machine stopped.
void FakeGrbl::cancel_jog(double now_s) {
  tick(now_s);
  queue_.clear();
  if (!moving_) return;
  const double t = machine_time(now_s);
  const double v = now_s < jog_start_s_ ? 0.0 : move_.speed(t);
  double x1 = 0, y1 = 0;
  move_.position(move_.duration_s() + 1e9, x1, y1);  // the move's end point
  const double dx = x1 - mpos_[0], dy = y1 - mpos_[1];
  const double n = std::hypot(dx, dy);
  moving_ = false;
  if (v <= 0 || n <= 0) {
    st_ = St::kIdle;
    planned_ = {mpos_[0], mpos_[1]};
    return;
  }
  decel_ = true;
  decel_t0_ = t;
  decel_v_ = v;
  decel_dx_ = dx / n;
  decel_dy_ = dy / n;
  decel_x0_ = mpos_[0];
  decel_y0_ = mpos_[1];
}

bool FakeGrbl::outside_soft_limits(double x, double y, double z) const {
  // system.c system_check_travel_limits.
  const double t[3] = {x, y, z};
  for (int i = 0; i < 3; ++i) {
    const double max = travel(i);
    if (p_.force_set_origin && homes_negative(i)) {
      if (t[i] < 0 || t[i] > max) return true;
    } else {
      if (t[i] > 0 || t[i] < -max) return true;
    }
  }
  return false;
}

// Moves the step counter to (nx, ny); the physical gantry follows unless it meets a switch.
void FakeGrbl::move_axes(double nx, double ny) {
  const double n[2] = {nx, ny};
  bool hit = false;
  for (int i = 0; i < 2; ++i) {
    const double q = q_[i] + (n[i] - mpos_[i]);
    const double clamped = std::clamp(q, 0.0, travel(i));
    // A switch closes when pressed past its trigger point (by more than a fraction of a step, so
    // rounding does not close it at exactly 0 or max_travel).
    if (std::fabs(clamped - q) > kSwitchPress_mm && p_.hard_limits) {
      // limits.c ISR: the switch stops the steppers at once (mc_reset) -> ALARM:1.
      mpos_[i] = n[i] - (q - clamped);
      hit = true;
    } else {
      mpos_[i] = n[i];  // with $21=0 the motor stalls at the frame: steps are lost
    }
    q_[i] = clamped;
  }
  if (hit) critical_alarm(1);
}

void FakeGrbl::start_homing(double now_s) {
  // system.c '$H' -> motion_control.c mc_homing_cycle: HOMING_CYCLE_0 (Z), then HOMING_CYCLE_1
  // (X and Y together). limits.c limits_go_home per cycle: search at $25 up to 1.5 x max travel,
  // debounce, pull off, locate at $24, pull off; each axis stops at its own switch.
  st_ = St::kHome;
  status_deferred_ = false;
  homing_fails_ = false;
  const double seek = p_.homing_seek_mm_min / 60.0, feed = p_.homing_feed_mm_min / 60.0;
  const double pull = p_.homing_pulloff_mm, deb = p_.homing_debounce_ms / 1000.0;
  auto to_switch = [&](int i) { return homes_negative(i) ? q_[i] : travel(i) - q_[i]; };
  const double rest = 4 * deb + 2 * pull / seek + pull / feed;
  double t = machine_time(now_s);
  if (!p_.z_limit_switch) {
    homing_fails_ = true;  // ALARM:9: no switch within the search distance
    homing_end_ = t + 1.5 * travel(2) / seek;
    return;
  }
  t += to_switch(2) / seek + rest;
  t += std::max(to_switch(0), to_switch(1)) / seek + rest;
  homing_end_ = t;
}

void FakeGrbl::finish_homing() {
  if (homing_fails_) {
    // limits.c: EXEC_ALARM_HOMING_FAIL_APPROACH, mc_reset; $H still answers ok; then the reset.
    q_[2] = homes_negative(2) ? 0.0 : travel(2);  // ran into the frame end
    send("ALARM:9");
    send("ok");
    st_ = St::kAlarm;
    held_input_.clear();
    line_.clear();
    g92_ = {0.0, 0.0};
    planned_ = {mpos_[0], mpos_[1]};
    wco_counter_ = ovr_counter_ = 0;
    booting_ = true;
    boot_done_s_ = 0.0;  // banner on the next tick
    return;
  }
  for (int i = 0; i < 3; ++i) {
    const bool neg = homes_negative(i);
    q_[i] = neg ? p_.homing_pulloff_mm : travel(i) - p_.homing_pulloff_mm;
    if (p_.force_set_origin) mpos_[i] = 0.0;
    else mpos_[i] = neg ? -travel(i) + p_.homing_pulloff_mm : -p_.homing_pulloff_mm;
  }
  planned_ = {mpos_[0], mpos_[1]};
  // mc_homing_cycle ends with protocol_execute_realtime: a '?' that came during the cycle is
  // answered now (state still Home), then system_execute_line returns and $H gets its ok.
  if (status_deferred_) out_ += status_report() + "\r\n";
  status_deferred_ = false;
  send("ok");
  st_ = St::kIdle;
}

void FakeGrbl::tick(double now_s) {
  if (!powered_) power_up(now_s);
  if (started_s_ < 0) started_s_ = now_s;
  if (p_.silent_after_s >= 0 && now_s - started_s_ > p_.silent_after_s) silent_ = true;
  if (booting_) {
    if (now_s < boot_done_s_) return;
    booting_ = false;
    send_banner();
  }
  if (critical_) return;
  const double t = machine_time(now_s);
  last_t_ = t;
  if (st_ == St::kHome) {
    if (t < homing_end_) return;
    finish_homing();
    if (!held_input_.empty()) {
      std::string held;
      held.swap(held_input_);
      receive(held, now_s);
    }
    return;
  }
  while (moving_ && now_s >= jog_start_s_) {
    st_ = St::kJog;
    double nx = 0, ny = 0;
    move_.position(t, nx, ny);
    const double frac = move_.length() > 0 ? move_.distance(t) / move_.length() : 1.0;
    if (alarm_this_move_ && frac >= 0.5) {
      alarm_this_move_ = false;
      move_axes(nx, ny);
      if (!critical_) critical_alarm(p_.alarm_code);
      return;
    }
    move_axes(nx, ny);
    if (critical_) return;
    if (!move_.done(t)) break;
    moving_ = false;
    // The next queued jog starts where this one ended (the fake stops at each junction; the real
    // planner blends them).
    if (!queue_.empty()) start_next_jog(move_t0_ + move_.duration_s());
  }
  if (decel_) {
    const double a = p_.acceleration_mm_s2;
    const double tau = std::min(t - decel_t0_, decel_v_ / a);
    const double d = decel_v_ * tau - 0.5 * a * tau * tau;
    move_axes(decel_x0_ + d * decel_dx_, decel_y0_ + d * decel_dy_);
    if (critical_) return;
    if (t - decel_t0_ >= decel_v_ / a) {
      decel_ = false;
      planned_ = {mpos_[0], mpos_[1]};
    }
  }
  if (st_ == St::kJog && !jogging()) st_ = St::kIdle;
}

std::string FakeGrbl::axes(double x, double y, double z) const {
  if (p_.report_inches) {
    return fmt::format("{:.4f},{:.4f},{:.4f}", x / kMmPerInch, y / kMmPerInch, z / kMmPerInch);
  }
  return fmt::format("{:.3f},{:.3f},{:.3f}", x, y, z);
}

// report.c report_realtime_status.
std::string FakeGrbl::status_report() {
  const bool busy = st_ == St::kHome || st_ == St::kJog || st_ == St::kHold;
  std::string r = "<";
  r += st_ == St::kIdle ? "Idle" : st_ == St::kJog ? "Jog" : st_ == St::kHome ? "Home" : st_ == St::kAlarm ? "Alarm" : "Hold:0";
  std::string pos;
  if (p_.report_wpos) {
    pos = "|WPos:" + axes(mpos_[0] - g54_[0] - g92_[0], mpos_[1] - g54_[1] - g92_[1], mpos_[2]);
  } else {
    pos = "|MPos:" + axes(mpos_[0], mpos_[1], mpos_[2]);
  }
  double rate = 0;  // stepper.c st_get_realtime_rate: the speed now (the ramp), mm/min
  if (moving_ && st_ == St::kJog) rate = move_.speed(last_t_) * 60.0;
  if (decel_) rate = std::max(0.0, decel_v_ - p_.acceleration_mm_s2 * (last_t_ - decel_t0_)) * 60.0;
  std::string fs = p_.report_inches ? fmt::format("|FS:{:.1f},0", rate / kMmPerInch) : fmt::format("|FS:{:.0f},0", rate);
  if (!p_.fs_first) r += pos;
  if (p_.report_buffer) {
    const int used = static_cast<int>(queue_.size()) + (moving_ ? 1 : 0);
    r += fmt::format("|Bf:{},{}", kPlannerBlocks - used, kRxBuffer);
  }
  r += fs;
  if (p_.fs_first) r += pos;
  std::string pins;
  for (int i = 0; i < 3; ++i) {
    if (q_[i] <= 0.0 || q_[i] >= travel(i)) pins += "XYZ"[i];
  }
  if (!pins.empty()) r += "|Pn:" + pins;
  if (wco_counter_ > 0) {
    --wco_counter_;
  } else {
    wco_counter_ = busy ? 29 : 9;  // config.h REPORT_WCO_REFRESH_BUSY/IDLE_COUNT - 1
    if (ovr_counter_ == 0) ovr_counter_ = 1;
    r += "|WCO:" + axes(g54_[0] + g92_[0], g54_[1] + g92_[1], 0.0);
  }
  if (ovr_counter_ > 0) {
    --ovr_counter_;
  } else {
    ovr_counter_ = busy ? 19 : 9;  // REPORT_OVR_REFRESH_BUSY/IDLE_COUNT - 1
    r += "|Ov:100,100,100";
  }
  return r + ">";
}

std::string FakeGrbl::take_output() {
  std::string o;
  o.swap(out_);
  if (silent_) o.clear();
  return o;
}

}  // namespace ipt::actuator
