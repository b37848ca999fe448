// Command bookkeeping on top of any GantryDriver, with no DDS: command ids and duplicates,
// workspace checks (refuse, never clamp), busy/fault refusals, and the settle dwell that turns
// "the hardware stopped" into GANTRY_SETTLED ("readings taken now belong to `pose`").
//
// Phases (mirror GantryPhase in idl/gantry.idl):
//   kUnknown  position not trusted (starting up, not homed, lost); MOVE_TO is refused until HOME
//   kSettled  at rest at pose, and settle_dwell_s has elapsed since the motion ended
//   kMoving   travelling, or stopped but still inside the settle dwell
//   kHoming   homing cycle running
//   kFault    alarm/stall/lost link; fault_text says why; only RESET (or HOME on sim) clears it
// A MOVE_TO may carry via points (at most kMaxVia): the controller drives the legs one after the
// other (each a straight driver move), stays MOVING at a via point (no dwell, no SETTLED) and
// settles only at the target. Every via point must lie inside the workspace, or the whole command
// is refused; a leg that ends short of its via point fails the command.
// Results (mirror GantryCommandResult): a MOVE_TO is ACCEPTED, then COMPLETED once SETTLED within
// position_tolerance_m of the target, FAILED if the hardware faulted or stopped elsewhere, CANCELLED
// by STOP. A STOP answers COMPLETED (nothing to stop) or CANCELLED (it ended a move).
#pragma once

#include <cstdint>
#include <deque>
#include <set>
#include <string>
#include <vector>

#include "ipt/actuator/gantry_driver.hpp"
#include "ipt/common/gantry.hpp"

namespace ipt::actuator {

using Phase = gantry::Phase;
using Result = gantry::CommandResult;
using CommandKind = gantry::CommandKind;

struct Waypoint {
  double x_m{0.0};
  double y_m{0.0};
};

inline constexpr std::size_t kMaxVia = 4;  // idl/gantry.idl: sequence<PlanarPose, 4> via

struct Command {
  std::uint64_t id{0};
  CommandKind kind{CommandKind::kMoveTo};
  double x_m{0.0};
  double y_m{0.0};
  double speed_m_s{0.0};  // 0 = default
  std::vector<Waypoint> via;  // MOVE_TO: legs through these before (x_m, y_m)
};

struct ControllerParams {
  double workspace_x_m{0.8};
  double workspace_y_m{0.8};
  double default_speed_m_s{0.03};
  double max_speed_m_s{0.05};
  double settle_dwell_s{0.5};          // wall time after the motion ends before SETTLED
  double position_tolerance_m{0.001};  // COMPLETED needs the pose this close to the target
};

struct GantryStatus {
  Phase phase{Phase::kUnknown};
  double x_m{0.0};
  double y_m{0.0};
  double speed_m_s{0.0};
  std::uint64_t command_id{0};
  Result result{Result::kNone};
  long fault_code{0};
  std::string fault_text;
  bool ready{false};  // the driver's bring-up is over and it is not faulted: commands are accepted

  bool operator==(const GantryStatus& o) const {
    return phase == o.phase && x_m == o.x_m && y_m == o.y_m && speed_m_s == o.speed_m_s &&
           command_id == o.command_id && result == o.result && fault_code == o.fault_code &&
           fault_text == o.fault_text && ready == o.ready;
  }
  bool operator!=(const GantryStatus& o) const { return !(*this == o); }
};

class GantryController {
 public:
  GantryController(GantryDriver& driver, ControllerParams params);

  void start(double now_s);
  // Returns true when the status should be published (always true, duplicates included, so that
  // a requester that lost our answer gets it again).
  bool handle(const Command& cmd, double now_s);
  // Advances driver and bookkeeping; true when the status changed.
  bool update(double now_s);

  const GantryStatus& status() const { return status_; }
  bool responsive() const { return driver_status_.responsive; }
  bool is_duplicate(std::uint64_t id) const { return seen_.count(id) != 0; }

 private:
  void refuse(const Command& cmd, const std::string& why);
  void remember(std::uint64_t id);
  void sync_from_driver();

  GantryDriver& driver_;
  ControllerParams p_;
  GantryStatus status_;
  DriverStatus driver_status_;
  std::set<std::uint64_t> seen_;
  std::deque<std::uint64_t> seen_order_;
  // The command in progress.
  bool active_{false};
  Command active_cmd_;
  bool stopping_{false};
  std::uint64_t stop_id_{0};
  std::uint64_t rejections_at_start_{0};
  std::vector<Waypoint> legs_;   // the active MOVE_TO's points still to reach, target last
  double leg_speed_m_s_{0.0};
  bool dwelling_{false};
  double dwell_end_s_{0.0};
  bool resetting_{false};
};

}  // namespace ipt::actuator
