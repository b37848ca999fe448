#include "ipt/actuator/gantry_controller.hpp"

#include <fmt/format.h>

#include <cmath>

namespace ipt::actuator {

namespace {
constexpr std::size_t kRememberedIds = 4096;
}

GantryController::GantryController(GantryDriver& driver, ControllerParams params)
    : driver_(driver), p_(params) {}

void GantryController::start(double now_s) {
  driver_.start(now_s);
  update(now_s);
}

void GantryController::remember(std::uint64_t id) {
  seen_.insert(id);
  seen_order_.push_back(id);
  if (seen_order_.size() > kRememberedIds) {
    seen_.erase(seen_order_.front());
    seen_order_.pop_front();
  }
}

void GantryController::refuse(const Command& cmd, const std::string& why) {
  status_.command_id = cmd.id;
  status_.result = Result::kRefused;
  status_.fault_text = why;
}

bool GantryController::handle(const Command& cmd, double now_s) {
  if (is_duplicate(cmd.id)) return true;  // already answered (or being answered): re-publish
  remember(cmd.id);
  update(now_s);
  switch (cmd.kind) {
    case CommandKind::kMoveTo: {
      const double speed = cmd.speed_m_s > 0 ? cmd.speed_m_s : p_.default_speed_m_s;
      auto inside = [&](double x, double y) {
        return std::isfinite(x) && std::isfinite(y) && x >= 0 && y >= 0 && x <= p_.workspace_x_m &&
               y <= p_.workspace_y_m;
      };
      if (!inside(cmd.x_m, cmd.y_m)) {
        refuse(cmd, fmt::format("target ({:.4f}, {:.4f}) m outside workspace [0, {}] x [0, {}] m", cmd.x_m,
                                cmd.y_m, p_.workspace_x_m, p_.workspace_y_m));
        return true;
      }
      if (cmd.via.size() > kMaxVia) {
        refuse(cmd, fmt::format("{} via points, at most {}", cmd.via.size(), kMaxVia));
        return true;
      }
      for (std::size_t k = 0; k < cmd.via.size(); ++k) {
        if (!inside(cmd.via[k].x_m, cmd.via[k].y_m)) {
          refuse(cmd, fmt::format("via point {} ({:.4f}, {:.4f}) m outside workspace [0, {}] x [0, {}] m", k + 1,
                                  cmd.via[k].x_m, cmd.via[k].y_m, p_.workspace_x_m, p_.workspace_y_m));
          return true;
        }
      }
      if (!(speed <= p_.max_speed_m_s)) {
        refuse(cmd, fmt::format("speed {} m/s above max_speed_m_s {}", speed, p_.max_speed_m_s));
        return true;
      }
      if (status_.phase == Phase::kFault) {
        refuse(cmd, "faulted: " + status_.fault_text + " (send RESET)");
        return true;
      }
      if (active_ || status_.phase == Phase::kMoving || status_.phase == Phase::kHoming) {
        refuse(cmd, fmt::format("busy with command {}", active_cmd_.id));
        return true;
      }
      legs_ = cmd.via;
      legs_.push_back({cmd.x_m, cmd.y_m});
      leg_speed_m_s_ = speed;
      const DriverReply r = driver_.move_to(legs_.front().x_m, legs_.front().y_m, speed, now_s);
      if (!r.accepted) {
        legs_.clear();
        refuse(cmd, r.text);
        return true;
      }
      break;
    }
    case CommandKind::kHome: {
      if (active_ || status_.phase == Phase::kMoving || status_.phase == Phase::kHoming) {
        refuse(cmd, fmt::format("busy with command {}", active_cmd_.id));
        return true;
      }
      const DriverReply r = driver_.home(now_s);
      if (!r.accepted) {
        refuse(cmd, r.text);
        return true;
      }
      legs_.clear();
      break;
    }
    case CommandKind::kStop: {
      if (!active_) {
        status_.command_id = cmd.id;
        status_.result = Result::kCompleted;
        return true;
      }
      driver_.stop(now_s);
      legs_.clear();
      stopping_ = true;
      stop_id_ = cmd.id;
      update(now_s);
      return true;
    }
    case CommandKind::kReset: {
      legs_.clear();
      active_ = false;
      dwelling_ = false;
      stopping_ = false;
      const DriverReply r = driver_.reset(now_s);
      if (!r.accepted) {
        status_.command_id = cmd.id;
        status_.result = Result::kFailed;
        status_.fault_text = r.text;
        return true;
      }
      resetting_ = true;
      active_cmd_ = cmd;
      status_.command_id = cmd.id;
      status_.result = Result::kAccepted;
      status_.fault_text.clear();
      status_.fault_code = 0;
      update(now_s);
      return true;
    }
  }
  active_ = true;
  active_cmd_ = cmd;
  dwelling_ = false;
  stopping_ = false;
  rejections_at_start_ = driver_status_.rejection_count;
  status_.command_id = cmd.id;
  status_.result = Result::kAccepted;
  status_.fault_text.clear();
  update(now_s);
  return true;
}

void GantryController::sync_from_driver() {
  status_.x_m = driver_status_.x_m;
  status_.y_m = driver_status_.y_m;
  status_.speed_m_s = driver_status_.speed_m_s;
  status_.ready = !driver_status_.starting && driver_status_.phase != DriverPhase::kFault;
}

bool GantryController::update(double now_s) {
  const GantryStatus before = status_;
  driver_status_ = driver_.update(now_s);
  sync_from_driver();
  const DriverStatus& d = driver_status_;

  if (resetting_) {
    // A RESET is over once the driver finished its bring-up; UNKNOWN (position lost) still counts
    // as done: the fault is cleared, HOME is the next step.
    if (d.phase == DriverPhase::kFault) {
      resetting_ = false;
      status_.result = Result::kFailed;
    } else if (!d.starting && d.phase != DriverPhase::kHoming) {
      resetting_ = false;
      status_.result = Result::kCompleted;
    }
  }

  if (d.phase == DriverPhase::kFault) {
    status_.phase = Phase::kFault;
    status_.fault_code = d.fault_code;
    status_.fault_text = d.fault_text;
    if (active_) {
      active_ = false;
      dwelling_ = false;
      status_.command_id = active_cmd_.id;
      status_.result = Result::kFailed;
    }
    return status_ != before;
  }
  if (active_ && d.rejection_count > rejections_at_start_) {
    // The controller rejected the line (GRBL error:N): the move failed, the gantry is still fine.
    active_ = false;
    dwelling_ = false;
    status_.command_id = active_cmd_.id;
    status_.result = Result::kFailed;
    status_.fault_code = d.last_rejection_code;
    status_.fault_text = d.last_rejection_text;
    status_.phase = Phase::kSettled;
    return status_ != before;
  }

  switch (d.phase) {
    case DriverPhase::kMoving:
      status_.phase = Phase::kMoving;
      break;
    case DriverPhase::kHoming:
      status_.phase = Phase::kHoming;
      break;
    case DriverPhase::kUnknown:
      status_.phase = Phase::kUnknown;
      if (!d.fault_text.empty()) status_.fault_text = d.fault_text;
      if (active_) {
        active_ = false;
        status_.command_id = active_cmd_.id;
        status_.result = active_cmd_.kind == CommandKind::kMoveTo ? Result::kFailed : Result::kCompleted;
      }
      break;
    case DriverPhase::kIdle:
      if (active_ && !stopping_ && active_cmd_.kind == CommandKind::kMoveTo && legs_.size() > 1) {
        // At a via point: on to the next leg at once (no dwell, no SETTLED), or fail here.
        const Waypoint at = legs_.front();
        const double err = std::hypot(d.x_m - at.x_m, d.y_m - at.y_m);
        const std::size_t k = active_cmd_.via.size() - (legs_.size() - 1) + 1;  // 1-based via index
        std::string why;
        if (err > p_.position_tolerance_m) {
          why = fmt::format("stopped at ({:.4f}, {:.4f}) m, {:.4f} m short of via point {}", d.x_m, d.y_m, err, k);
        } else {
          legs_.erase(legs_.begin());
          const DriverReply r = driver_.move_to(legs_.front().x_m, legs_.front().y_m, leg_speed_m_s_, now_s);
          if (r.accepted) {
            status_.phase = Phase::kMoving;
            break;
          }
          why = fmt::format("leg after via point {} refused: {}", k, r.text);
        }
        legs_.clear();
        active_ = false;
        dwelling_ = false;
        status_.phase = Phase::kSettled;
        status_.command_id = active_cmd_.id;
        status_.result = Result::kFailed;
        status_.fault_text = why;
        break;
      }
      if (active_) {
        if (!dwelling_) {
          dwelling_ = true;
          dwell_end_s_ = now_s + p_.settle_dwell_s;
        }
        if (now_s < dwell_end_s_) {
          status_.phase = Phase::kMoving;  // stopped, but not yet settled
          status_.speed_m_s = 0;
          break;
        }
        active_ = false;
        dwelling_ = false;
        status_.phase = Phase::kSettled;
        status_.fault_code = 0;
        if (stopping_) {
          stopping_ = false;
          status_.command_id = stop_id_;
          status_.result = Result::kCancelled;
        } else if (active_cmd_.kind == CommandKind::kMoveTo) {
          const double err = std::hypot(d.x_m - active_cmd_.x_m, d.y_m - active_cmd_.y_m);
          status_.command_id = active_cmd_.id;
          if (err <= p_.position_tolerance_m) {
            status_.result = Result::kCompleted;
            status_.fault_text.clear();
          } else {
            status_.result = Result::kFailed;
            status_.fault_text = fmt::format("stopped at ({:.4f}, {:.4f}) m, {:.4f} m short of the target",
                                             d.x_m, d.y_m, err);
          }
        } else {
          status_.command_id = active_cmd_.id;
          status_.result = Result::kCompleted;
          status_.fault_text.clear();
        }
      } else {
        status_.phase = Phase::kSettled;
        if (before.phase == Phase::kFault || before.phase == Phase::kUnknown || before.phase == Phase::kHoming) {
          status_.fault_code = 0;  // recovered (reconnect, unlock, homed): the old fault no longer holds
          status_.fault_text.clear();
        }
      }
      break;
    case DriverPhase::kFault:
      break;  // handled above
  }
  return status_ != before;
}

}  // namespace ipt::actuator
