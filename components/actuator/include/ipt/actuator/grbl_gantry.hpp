// GRBL 1.1 controller on a serial port.
//
// Bring-up (asynchronous, driven by update()): open the port raw -> (optionally) flush and soft
// reset -> wait for the "Grbl 1.1x ['$' for help]" banner -> `$$` and check $130/$131 (max travel)
// and $110/$111 (max rate) against the configured workspace and speed -> `$H` (home) or `$X`
// (unlock) as configured -> kIdle. Moves are `$J=G90 G21 X.. Y.. F..` jogs; `?` is polled every
// status_period_s and the report (fields in any order, MPos or WPos+WCO) gives pose and state.
//
// Faults (phase kFault, fault_text says why): ALARM:N (with the GRBL alarm text), no banner, no
// reply to a line within reply_timeout_s (lost reply), no status report within status_timeout_s,
// port errors, settings that cannot serve the workspace, an unexpected banner (controller reset).
// error:N on a jog is a rejection: the move fails, the gantry stays usable.
// stop(): jog cancel (0x85) while jogging, feed hold ('!') otherwise. reset(): soft reset (0x18)
// and the bring-up again; after a reset in motion GRBL needs `$X` or `$H`, which bring-up sends.
// A port that cannot be opened or hangs up (USB unplugged, fake restarted) is a FAULT; the driver
// tries to open it again every reconnect_period_s and then runs the whole bring-up.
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
  bool reset_on_connect{true};      // flush + soft reset after opening, to get a fresh banner
  std::string startup{"unlock"};    // "home" ($H) | "unlock" ($X) | "none"
  double banner_timeout_s{5.0};
  double reply_timeout_s{2.0};      // ok/error for ordinary lines
  double homing_timeout_s{60.0};    // ok for $H (sent when the cycle ends)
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

 private:
  enum class Link { kClosed, kAwaitBanner, kAwaitSettings, kAwaitStartup, kReady, kFault };
  enum class Purpose { kOther, kSettings, kStartup, kJog, kHome };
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
  bool check_settings(std::string& why) const;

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
