// The one seam between the actuator node and gantry hardware: a real GRBL controller on a serial
// port (grbl_gantry.hpp) or its kinematic twin (sim_gantry.hpp). Both are picked by the config
// string `driver` and driven by the same GantryController, so the node cannot tell them apart.
//
// Calls are non-blocking and single-threaded: the controller calls update() at ~50 Hz and the
// driver advances its own state (sim: integrates motion; grbl: reads the serial port, polls status,
// checks reply timeouts). Hardware errors never throw: they become DriverPhase::kFault with a text.
#pragma once

#include <cstdint>
#include <string>

namespace ipt::actuator {

// What the hardware is doing right now (not the command bookkeeping, which is the controller's).
enum class DriverPhase {
  kUnknown,  // connected but position not trusted (not homed, position lost, starting up)
  kIdle,     // at rest, position trusted
  kMoving,   // executing a move (from acceptance until the hardware reports it stopped)
  kHoming,   // running the homing cycle
  kFault     // alarm / stall / lost link: fault_code and fault_text say why; reset() to clear
};

struct DriverStatus {
  DriverPhase phase{DriverPhase::kUnknown};
  double x_m{0.0};  // measured (GRBL MPos) or simulated position, gantry frame
  double y_m{0.0};
  double speed_m_s{0.0};
  long fault_code{0};
  std::string fault_text;
  // Rejections of an accepted-then-sent move (GRBL error:N): counted so the controller can fail the
  // command without faulting the gantry; the position is still trusted.
  std::uint64_t rejection_count{0};
  long last_rejection_code{0};
  std::string last_rejection_text;
  // False when the driver has gone silent on purpose (sim failure knob): the node stops publishing.
  bool responsive{true};
  // True while the driver is still bringing the hardware up (connect, banner, unlock/home).
  bool starting{false};
};

// Immediate answer to a request: accepted (work started) or refused with a reason.
struct DriverReply {
  bool accepted{false};
  std::string text;
  static DriverReply ok() { return {true, ""}; }
  static DriverReply refused(std::string why) { return {false, std::move(why)}; }
};

class GantryDriver {
 public:
  GantryDriver() = default;
  virtual ~GantryDriver() = default;
  GantryDriver(const GantryDriver&) = delete;
  GantryDriver& operator=(const GantryDriver&) = delete;

  virtual const char* name() const = 0;
  // Connects / brings the hardware up (may take several update() calls to finish).
  virtual void start(double now_s) = 0;
  // Straight move to (x, y) at speed, SI units. The controller has already checked the workspace.
  virtual DriverReply move_to(double x_m, double y_m, double speed_m_s, double now_s) = 0;
  virtual DriverReply home(double now_s) = 0;
  // Decelerate and hold (GRBL jog cancel); the move in progress ends.
  virtual void stop(double now_s) = 0;
  // Clear a fault (GRBL soft reset + unlock/home); position may be lost.
  virtual DriverReply reset(double now_s) = 0;
  // Advances the driver to `now_s` (monotonic seconds) and returns its status.
  virtual DriverStatus update(double now_s) = 0;
};

}  // namespace ipt::actuator
