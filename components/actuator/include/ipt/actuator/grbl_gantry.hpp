// GRBL 1.1 controller on a serial port. The firmware references are to gnea/grbl v1.1h.
//
// Bring-up (asynchronous, driven by update()): open the port raw -> wait up to boot_wait_s for the
// banner of the reset that opening an Arduino's port causes (DTR) -> only if none came (a board
// without DTR reset) and reset_on_connect, soft reset 0x18 and wait banner_timeout_s -> `$I`
// (build options: [OPT:..Z..] = HOMING_FORCE_SET_ORIGIN) -> `$$` -> frame and settings checks ->
// `$H` (home) or `$X` (unlock) as configured -> kIdle. A banner before the startup command (two
// resets racing) restarts the bring-up instead of faulting.
//
// Frame. GRBL's machine space after homing is [-$130, 0] (limits.c limits_go_home, system.c
// system_check_travel_limits), or [0, $130] for an axis whose $23 bit is set on a build with
// HOMING_FORCE_SET_ORIGIN. The gantry frame is [0, workspace]: gantry = MPos + offset with offset
// $130 (resp. 0) per axis. Jogs are `$J=G53 G21 X.. Y.. F..` in machine coordinates, so a G54/G92
// work offset cannot move the target. $13=1 (inches) is converted (reports x 25.4). MPos is 0 at
// every power-up or DTR reset wherever the gantry stands, so it is trusted only after `$H`, or,
// with startup "unlock"/"none", when the operator states where the gantry is (unlock_x_m/
// unlock_y_m; needs $20=0 because GRBL's soft limits assume the homed frame). Until then the pose
// is not updated from reports (the last known pose is kept; no (0, 0) during bring-up or reset).
//
// Homing: GRBL sends no status report during the cycle, so no `?` is sent and no status timeout
// runs while `$H` is pending; the `ok` must come within max(homing_timeout_s, the worst case of
// GRBL's own search computed from $$: 1.5 x travel at $25 plus pull-off and locate per cycle).
//
// Faults (phase kFault, fault_text says why): ALARM:N (with the GRBL alarm text; kept when GRBL
// then resets itself, as after ALARM:3/6-9, protocol.c), no banner, no reply to a line within
// reply_timeout_s (lost reply), no status report within status_timeout_s, port errors, settings that
// cannot serve the workspace, an unexpected banner (controller reset). error:N on a jog is a
// rejection: the move fails, the gantry stays usable.
// stop(): jog cancel (0x85; serial.c acts on it only in Jog). reset(): soft reset (0x18) and the
// bring-up again. A port that cannot be opened or hangs up (USB unplugged, fake restarted) is a
// FAULT; the driver tries to open it again every reconnect_period_s and then runs the whole bring-up.
#pragma once

#include <deque>
#include <map>
#include <string>
#include <vector>

#include "ipt/actuator/gantry_driver.hpp"
#include "ipt/actuator/grbl_protocol.hpp"
#include "ipt/actuator/serial_port.hpp"

namespace ipt::actuator {

struct GrblParams {
  std::string port{"/dev/ttyUSB0"};
  int baud{115200};
  bool reset_on_connect{true};      // no banner within boot_wait_s after opening: soft reset 0x18
  double boot_wait_s{2.5};          // after opening, wait this long for the DTR-reset banner
  std::string startup{"home"};      // "home" ($H) | "unlock" ($X) | "none"
  double unlock_x_m{-1.0};          // unlock/none: the operator states the gantry pose (<0 = unknown)
  double unlock_y_m{-1.0};
  double banner_timeout_s{5.0};
  double reply_timeout_s{2.0};      // ok/error for ordinary lines
  double homing_timeout_s{60.0};    // ok for $H (sent when the cycle ends); raised to GRBL's worst case
  double status_period_s{0.2};      // `?` poll period (5 Hz)
  double status_timeout_s{1.0};     // a `?` unanswered this long is a lost link
  bool verify_settings{true};
  double workspace_x_m{0.8};        // $130/$131 must be >= these
  double workspace_y_m{0.8};
  double max_speed_m_s{0.05};       // $110/$111 must be >= this
  double position_tolerance_m{0.0005};
  double reconnect_period_s{1.0};   // port missing or hung up: try to open it again this often (0 = never)
};

class GrblGantry final : public GantryDriver {
 public:
  explicit GrblGantry(GrblParams params);

  const char* name() const override { return "grbl"; }
  void start(double now_s) override;
  DriverReply move_to(double x_m, double y_m, double speed_m_s, double now_s) override;
  DriverReply home(double now_s) override;
  void stop(double now_s) override;
  DriverReply reset(double now_s) override;
  DriverStatus update(double now_s) override;

  const std::string& version() const { return version_; }
  const std::map<int, double>& settings() const { return settings_; }
  // gantry = machine + offset, mm (valid once the settings were read).
  double offset_x_mm() const { return offset_mm_[0]; }
  double offset_y_mm() const { return offset_mm_[1]; }
  double homing_timeout_s() const { return homing_timeout_eff_s_; }

 private:
  enum class Link { kClosed, kAwaitBoot, kAwaitBanner, kAwaitInfo, kAwaitSettings, kAwaitStartup, kReady, kFault };
  enum class Purpose { kOther, kInfo, kSettings, kStartup, kJog, kHome };
  struct Pending {
    std::string line;
    Purpose purpose;
    double sent_s;
  };

  const DriverStatus& poll(double now_s);
  void fault(long code, const std::string& text);
  // The port failed: fault, close it, and schedule a re-open.
  void lose_port(const std::string& text, double now_s);
  bool write_raw(const std::string& bytes, double now_s);
  bool send_line(const std::string& line, Purpose purpose, double now_s);
  void begin_bringup(double now_s);
  void handle_line(const std::string& line, double now_s);
  void handle_status(const grbl::StatusReport& r, double now_s);
  void on_ok_or_error(bool ok, int code, double now_s);
  void after_banner(double now_s);
  void after_settings(double now_s);
  void after_unlock();
  void forget_controller_state();
  void reset_status();
  bool check_settings(std::string& why);
  bool homing_pending() const;

  GrblParams p_;
  SerialPort port_;
  Link link_{Link::kClosed};
  DriverStatus st_;
  std::string rx_;
  std::deque<Pending> pending_;
  double banner_deadline_s_{0.0};
  std::string version_;
  std::map<int, double> settings_;
  std::vector<double> last_wco_mm_;
  bool force_origin_{false};        // [OPT:..Z..]
  double offset_mm_[2]{0.0, 0.0};
  double unit_mm_{1.0};             // 25.4 with $13=1
  bool await_stated_pose_{false};   // unlock with a stated pose: the next report fixes the offset
  double homing_timeout_eff_s_{60.0};
  double last_status_query_s_{-1e9};
  bool status_outstanding_{false};
  double status_sent_s_{0.0};
  // Motion bookkeeping: a jog/home is over when a report requested after its `ok` shows Idle.
  bool motion_active_{false};
  bool motion_acked_{false};
  double motion_ack_s_{0.0};
  bool homing_{false};
  int idle_reports_{0};
  bool position_trusted_{false};
  double target_x_m_{0.0}, target_y_m_{0.0};
  int bad_status_lines_{0};
  bool port_lost_{false};
  double reopen_at_s_{0.0};
};

}  // namespace ipt::actuator
