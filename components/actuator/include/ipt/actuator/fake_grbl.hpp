// A fake GRBL 1.1 controller: the protocol engine behind ipt-fake-grbl. Bytes in, bytes out, time
// advanced explicitly; the executable puts it on a real pty. Machine space is [0, max_travel] mm
// per axis with home at (0, 0) (GRBL built with HOMING_FORCE_SET_ORIGIN).
//
// Speaks: banner after reset (with a delay), `$$`, `$X`, `$H`, `$J=G90|G91 G21 X Y F` jogs with
// soft limits (error:15) or, with soft limits off, a hard-limit ALARM:1 at the travel end;
// realtime `?` (status report; MPos or WPos+WCO; optionally FS first), `!` (feed hold cancels a
// jog), 0x85 (jog cancel), 0x18 (soft reset; ALARM:3 when in motion). Other G-code lines get ok.
// Failure knobs: error reply to the Nth jog, alarm during the Nth jog, drop the ok of the Nth jog,
// go silent after N s.
#pragma once

#include <cstdint>
#include <string>

#include "ipt/actuator/motion_profile.hpp"
#include "ipt/common/config.hpp"

namespace ipt::actuator {

struct FakeGrblParams {
  std::string version{"1.1h"};
  double banner_delay_s{0.1};
  double time_scale{1.0};          // machine time runs this many times faster than the wall clock
  double max_travel_x_mm{800.0};   // $130
  double max_travel_y_mm{800.0};   // $131
  double max_rate_x_mm_min{3000.0};  // $110
  double max_rate_y_mm_min{3000.0};  // $111
  double acceleration_mm_s2{100.0};  // $120/$121
  bool homing_enabled{true};       // $22: boot in Alarm until $H or $X
  bool soft_limits{true};          // $20
  double homing_duration_s{1.0};   // machine time
  double start_x_mm{400.0};
  double start_y_mm{400.0};
  bool report_wpos{false};         // $10=0: WPos + WCO instead of MPos
  double wco_x_mm{0.0};
  double wco_y_mm{0.0};
  bool fs_first{false};
  double jog_start_delay_s{0.0};   // wall time a jog stays Idle after its ok (real planner start latency)            // put FS before the position field (order must not matter)
  int error_on_jog{0};             // Nth jog answered error:<error_code> (0 = never)
  int error_code{15};
  int alarm_on_jog{0};             // Nth jog raises ALARM:<alarm_code> half-way (0 = never)
  int alarm_code{1};
  int drop_ok_on_jog{0};           // Nth jog runs but its ok is never sent (0 = never)
  double silent_after_s{-1.0};     // stop answering anything after this wall time (<0 = never)
};

config::Schema fake_grbl_schema();
FakeGrblParams fake_grbl_params(const config::Config& cfg);

class FakeGrbl {
 public:
  explicit FakeGrbl(FakeGrblParams params);

  // Feeds received bytes at wall time now_s; replies are appended to the output buffer.
  void receive(const std::string& bytes, double now_s);
  // Advances motion and timers to now_s.
  void tick(double now_s);
  // Takes what is to be written to the port.
  std::string take_output();

  const std::string& state() const { return state_; }
  double x_mm() const { return x_; }
  double y_mm() const { return y_; }
  int jogs() const { return jogs_; }

 private:
  void soft_reset(double now_s);
  void handle_line(const std::string& line, double now_s);
  void handle_jog(const std::string& line, double now_s);
  void send(const std::string& line) { out_ += line + "\r\n"; }
  std::string status_report();
  double machine_time(double now_s) const { return now_s * p_.time_scale; }
  void stop_motion(double now_s);

  FakeGrblParams p_;
  std::string out_;
  std::string line_;
  std::string state_{"Idle"};
  double x_{0}, y_{0};
  bool booting_{true};
  double boot_done_s_{0.0};
  bool alarm_on_boot_{false};
  bool moving_{false};
  LinearMove move_;
  double feed_mm_min_{0};
  bool alarm_this_move_{false};
  bool limit_this_move_{false};
  double homing_end_{0.0};
  bool homing_{false};
  int jogs_{0};
  int reports_{0};
  double started_s_{-1.0};
  bool silent_{false};
  double jog_start_s_{0.0};
};

}  // namespace ipt::actuator
