// A fake GRBL 1.1h controller: the protocol engine behind ipt-fake-grbl. Bytes in, bytes out, time
// advanced explicitly; the executable puts it on a real pty. The specification is the firmware
// (gnea/grbl v1.1h); each behaviour below names the function it reproduces. No firmware code is
// copied: this is a model of what the serial port shows.
//
// Frame. The gantry is modelled physically: per axis a position q in mm from the axis' min-end limit
// switch, switches at q = 0 and q = max_travel. What the firmware reports is its step counter
// sys_position (MPos), which is 0 at power-up wherever the gantry stands (main.c) and is set by the
// homing cycle (limits.c limits_go_home): to -pulloff when the axis homes towards + ($23 bit clear),
// to -max_travel + pulloff when it homes towards - ($23 bit set); with the build option
// HOMING_FORCE_SET_ORIGIN (force_set_origin, [OPT:Z] in $I) to 0. Soft limits ($20,
// system.c system_check_travel_limits) accept targets in [-max_travel, 0], or [0, max_travel] for a
// $23-set axis with HOMING_FORCE_SET_ORIGIN. A move beyond a switch with hard limits on ($21)
// raises ALARM:1; with $21=0 the axis stalls at the frame end and loses steps.
//
// Speaks: the power-up banner after boot_delay_s (an Arduino's bootloader; the executable calls
// power_up() when the pty is opened, as a DTR line resets the board), "[MSG:'$H'|'$X' to unlock]"
// when booting into Alarm ($22=1 at power-up, HOMING_INIT_LOCK; after a soft reset only if it was
// in Alarm, main.c/protocol.c protocol_main_loop), `$$` (all 1.1 settings), `$I`, `$G`, `$#`, `$X`,
// `$H` (Z cycle first, then X+Y, config.h HOMING_CYCLE_0/1; no status report while it runs: a `?`
// is answered once when it ends, before its ok; no Z switch -> ALARM:9), `$N=value` for the modelled
// settings, `$J=` jogs (G53 machine / G90 work / G91 incremental, G20/G21; Idle or Jog state only,
// else error:8, system.c; queued behind a running jog like the planner, jog.c), G10 L2/L20 P0/P1,
// G92, G92.1 (the WCO that G90 jogs and WPos reports use, gcode.c), realtime `?` (report.c
// report_realtime_status: state, MPos|WPos, Bf only with $10 bit 1, FS ramp, Pn, WCO every
// 10 (idle) / 30 (busy) reports or after a change, Ov after it; inches with $13=1), 0x85 (jog
// cancel, only in Jog; decelerates and flushes the queue, serial.c/protocol.c), `!` (in Jog: a jog
// cancel; in Idle: Hold:0 until `~`), 0x18 (soft reset: ALARM:3 in motion, ALARM:6 + ok while
// homing, then the banner; protocol.c/motion_control.c mc_reset). ALARM:1/2 are critical: GRBL
// prints "[MSG:Reset to continue]" and then answers nothing (no ok, no status report) until 0x18
// (protocol.c protocol_exec_rt_system). Other G-code lines get error:20: motion by G-code is not
// simulated (the driver only jogs).
// Failure knobs: error reply to the Nth jog, hard-limit alarm during the Nth jog, drop the ok of the
// Nth jog, go silent after N s.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <string>

#include "ipt/actuator/motion_profile.hpp"
#include "ipt/common/config.hpp"

namespace ipt::actuator {

struct FakeGrblParams {
  std::string version{"1.1h"};
  double boot_delay_s{1.5};        // power-up / DTR reset -> banner (wall time; an Uno's bootloader)
  double banner_delay_s{0.02};     // soft reset (0x18) -> banner (wall time)
  bool dtr_reset_on_open{true};    // executable: opening the pty resets the board (Arduino DTR)
  double time_scale{1.0};          // machine time runs this many times faster than the wall clock
  double max_travel_x_mm{800.0};   // $130
  double max_travel_y_mm{800.0};   // $131
  double max_travel_z_mm{50.0};    // $132
  double max_rate_x_mm_min{3000.0};  // $110
  double max_rate_y_mm_min{3000.0};  // $111
  double acceleration_mm_s2{100.0};  // $120/$121
  bool homing_enabled{true};       // $22
  bool soft_limits{true};          // $20
  bool hard_limits{true};          // $21
  int homing_dir_mask{0};          // $23: bit set = that axis homes towards its min end
  bool force_set_origin{false};    // build option HOMING_FORCE_SET_ORIGIN ([OPT:Z])
  double homing_feed_mm_min{100.0};   // $24 (locate)
  double homing_seek_mm_min{1500.0};  // $25 (search)
  int homing_debounce_ms{250};     // $26
  double homing_pulloff_mm{2.0};   // $27
  bool z_limit_switch{true};       // false: the Z-first homing cycle finds no switch -> ALARM:9
  double start_x_mm{400.0};        // physical position at launch, mm from the min-end switch
  double start_y_mm{400.0};
  double start_z_mm{40.0};
  bool report_wpos{false};         // $10 bit 0 clear: WPos instead of MPos
  bool report_buffer{false};       // $10 bit 1: Bf field
  bool report_inches{false};       // $13=1: positions in inches, rates in in/min
  double wco_x_mm{0.0};            // G54 offset stored in EEPROM (survives resets)
  double wco_y_mm{0.0};
  bool fs_first{false};            // test knob: FS before the position field (order must not matter)
  double jog_start_delay_s{0.0};   // wall time a jog stays Idle after its ok (planner start latency)
  int error_on_jog{0};             // Nth jog answered error:<error_code> (0 = never)
  int error_code{15};
  int alarm_on_jog{0};             // Nth jog raises ALARM:<alarm_code> half-way (0 = never)
  int alarm_code{1};               // 1 (hard limit) or 2 (soft limit): both critical
  int drop_ok_on_jog{0};           // Nth jog runs but its ok is never sent (0 = never)
  double silent_after_s{-1.0};     // stop answering anything after this wall time (<0 = never)
  bool brownout_on_first_byte{false};  // the first byte after the first banner reboots the board
};

config::Schema fake_grbl_schema();
FakeGrblParams fake_grbl_params(const config::Config& cfg);

class FakeGrbl {
 public:
  explicit FakeGrbl(FakeGrblParams params);

  // Power-up or hardware reset (DTR): reboot after boot_delay_s, MPos = 0, Alarm if $22=1.
  void power_up(double now_s);
  // Feeds received bytes at wall time now_s; replies are appended to the output buffer.
  void receive(const std::string& bytes, double now_s);
  // Advances motion and timers to now_s.
  void tick(double now_s);
  // Takes what is to be written to the port.
  std::string take_output();

  // "Idle", "Jog", "Home", "Alarm", "Hold:0", or "Boot" while rebooting.
  std::string state() const;
  double x_mm() const { return mpos_[0]; }  // reported machine position
  double y_mm() const { return mpos_[1]; }
  double physical_x_mm() const { return q_[0]; }  // from the min-end switch
  double physical_y_mm() const { return q_[1]; }
  int jogs() const { return jogs_; }
  std::size_t queued_jogs() const { return queue_.size(); }

 private:
  struct Jog {
    double x, y, feed_mm_min;
    bool alarm;  // failure knob: this jog raises the alarm half-way
  };
  void soft_reset(double now_s);
  void handle_line(const std::string& line, double now_s);
  void handle_jog(const std::string& body, double now_s);
  void handle_gcode(const std::string& line);
  void handle_setting(const std::string& line);
  void start_homing(double now_s);
  void finish_homing();
  void start_next_jog(double t_machine);
  void cancel_jog(double now_s);
  void critical_alarm(int code);
  void move_axes(double nx, double ny);
  bool outside_soft_limits(double x, double y, double z) const;
  void send(const std::string& line) { out_ += line + "\r\n"; }
  void send_banner();
  std::string status_report();
  std::string axes(double x, double y, double z) const;
  double machine_time(double now_s) const { return now_s * p_.time_scale; }
  double travel(int i) const { return i == 0 ? p_.max_travel_x_mm : i == 1 ? p_.max_travel_y_mm : p_.max_travel_z_mm; }
  bool homes_negative(int i) const { return (p_.homing_dir_mask >> i) & 1; }
  bool jogging() const { return moving_ || decel_; }

  FakeGrblParams p_;
  std::string out_;
  std::string line_;
  enum class St { kIdle, kJog, kHome, kAlarm, kHold } st_{St::kIdle};
  std::array<double, 3> q_{};     // physical, mm from the min-end switch
  std::array<double, 3> mpos_{};  // reported machine position (step counter), mm
  std::array<double, 2> g54_{};   // EEPROM work offset
  std::array<double, 2> g92_{};   // G92 offset (cleared by any reset)
  std::array<double, 2> planned_{};  // parser position: end of the last queued jog
  bool powered_{false};
  bool booting_{false};
  double boot_done_s_{0.0};
  bool critical_{false};          // ALARM:1/2 loop: only 0x18 is heard
  // Jogs: the one running and the planner queue behind it.
  bool moving_{false};
  LinearMove move_;
  double move_feed_mm_min_{0};
  double move_t0_{0};             // machine time the running jog started
  double last_t_{0};              // machine time of the last tick
  std::deque<Jog> queue_;
  bool alarm_this_move_{false};
  // Jog cancel: deceleration from speed v along unit direction (dx, dy).
  bool decel_{false};
  double decel_t0_{0}, decel_v_{0}, decel_dx_{0}, decel_dy_{0}, decel_x0_{0}, decel_y0_{0};
  // Homing.
  double homing_end_{0.0};
  bool homing_fails_{false};
  bool status_deferred_{false};
  std::string held_input_;       // bytes that arrived during the homing cycle (processed after it)
  int jogs_{0};
  int wco_counter_{0};
  int ovr_counter_{0};
  double started_s_{-1.0};
  bool silent_{false};
  int banners_sent_{0};
  bool browned_out_{false};
  double jog_start_s_{0.0};
};

}  // namespace ipt::actuator
