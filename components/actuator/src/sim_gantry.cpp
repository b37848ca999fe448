#include "ipt/actuator/sim_gantry.hpp"

#include <cmath>
#include <fmt/format.h>

namespace ipt::actuator {

SimGantry::SimGantry(SimGantryParams params) : p_(params), rng_(params.seed) {
  st_.x_m = p_.start_x_m;
  st_.y_m = p_.start_y_m;
}

void SimGantry::start(double now_s) {
  start_wall_s_ = now_s;
  st_.phase = DriverPhase::kIdle;  // the twin starts at a known pose
}

DriverReply SimGantry::move_to(double x_m, double y_m, double speed_m_s, double now_s) {
  if (st_.phase == DriverPhase::kFault) return DriverReply::refused("faulted: " + st_.fault_text);
  if (st_.phase == DriverPhase::kUnknown) return DriverReply::refused("position unknown: HOME first");
  if (moving_ || homing_) return DriverReply::refused("busy");
  if (p_.refuse_moves) return DriverReply::refused("sim hardware refuses moves (failure knob refuse_moves)");
  if (x_m < 0 || y_m < 0 || x_m > p_.limit_x_m || y_m > p_.limit_y_m) {
    return DriverReply::refused(fmt::format("target ({:.4f}, {:.4f}) m outside soft limits [0, {}] x [0, {}] m",
                                            x_m, y_m, p_.limit_x_m, p_.limit_y_m));
  }
  ++moves_accepted_;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // Draw both numbers on every move so the random sequence does not depend on the knobs' values.
  const double stall_draw = u(rng_);
  const double where = 0.2 + 0.6 * u(rng_);
  const bool stall = stall_draw < p_.stall_probability || moves_accepted_ == p_.stall_at_move;
  stall_fraction_ = stall ? where : -1.0;
  lose_after_this_move_ = moves_accepted_ == p_.lose_position_at_move;
  move_ = LinearMove(st_.x_m, st_.y_m, x_m, y_m, speed_m_s, p_.acceleration_m_s2, sim_time(now_s));
  moving_ = true;
  st_.phase = DriverPhase::kMoving;
  return DriverReply::ok();
}

DriverReply SimGantry::home(double now_s) {
  if (moving_ || homing_) return DriverReply::refused("busy");
  if (p_.refuse_moves) return DriverReply::refused("sim hardware refuses moves (failure knob refuse_moves)");
  homing_ = true;
  homing_end_sim_s_ = sim_time(now_s) + p_.homing_duration_s;
  st_.phase = DriverPhase::kHoming;
  st_.fault_code = 0;
  st_.fault_text.clear();
  return DriverReply::ok();
}

void SimGantry::stop(double now_s) {
  if (!moving_) return;
  // Freeze where we are; the deceleration ramp is short against a 3 cm/s move and not modelled.
  update(now_s);
  moving_ = false;
  st_.speed_m_s = 0;
  if (st_.phase == DriverPhase::kMoving) st_.phase = DriverPhase::kIdle;
}

DriverReply SimGantry::reset(double now_s) {
  update(now_s);
  const bool was_moving = moving_ || homing_;
  moving_ = homing_ = false;
  st_.speed_m_s = 0;
  st_.fault_code = 0;
  st_.fault_text.clear();
  // Like GRBL: a reset in motion loses steps, so the position is no longer trusted.
  st_.phase = was_moving ? DriverPhase::kUnknown
              : (st_.phase == DriverPhase::kUnknown ? DriverPhase::kUnknown : DriverPhase::kIdle);
  return DriverReply::ok();
}

DriverStatus SimGantry::update(double now_s) {
  st_.responsive = !(p_.silent_after_s >= 0 && now_s - start_wall_s_ > p_.silent_after_s);
  const double t = sim_time(now_s);
  if (homing_) {
    if (t >= homing_end_sim_s_) {
      homing_ = false;
      st_.x_m = st_.y_m = 0.0;
      st_.phase = DriverPhase::kIdle;
    }
    return st_;
  }
  if (!moving_) return st_;
  double x = 0, y = 0;
  move_.position(t, x, y);
  const double fraction = move_.length() > 0 ? move_.distance(t) / move_.length() : 1.0;
  if (stall_fraction_ >= 0 && fraction >= stall_fraction_) {
    moving_ = false;
    st_.x_m = x;
    st_.y_m = y;
    st_.speed_m_s = 0;
    st_.phase = DriverPhase::kFault;
    st_.fault_code = 1;
    st_.fault_text = fmt::format("stall at ({:.4f}, {:.4f}) m during move {} (sim failure knob)", x, y,
                                 moves_accepted_);
    return st_;
  }
  st_.x_m = x;
  st_.y_m = y;
  st_.speed_m_s = move_.speed(t) * p_.speed_up;
  if (move_.done(t)) {
    moving_ = false;
    st_.speed_m_s = 0;
    if (lose_after_this_move_) {
      st_.phase = DriverPhase::kUnknown;
      st_.fault_text = fmt::format("position lost after move {} (sim failure knob): HOME required",
                                   moves_accepted_);
    } else {
      st_.phase = DriverPhase::kIdle;
    }
  }
  return st_;
}

}  // namespace ipt::actuator
