#include "ipt/actuator/actuator_config.hpp"

#include <cstdint>
#include <set>

#include "ipt/actuator/grbl_gantry.hpp"
#include "ipt/actuator/sim_gantry.hpp"

namespace ipt::actuator {

config::Schema actuator_schema() {
  config::Schema s;
  s.add_string("vehicle_id", "vehicle-1", "Vehicle this gantry belongs to: key of GantryState, filter of GantryCommand");
  s.add_string("driver", "sim", "Gantry hardware: sim (kinematic twin) or grbl (GRBL 1.1 on a serial port)", {"sim", "grbl"});
  s.add_double("workspace.x_m", 0.8, 0.01, 5.0, "m", "Soft limit: MOVE_TO with x outside [0, x_m] is REFUSED, never clamped");
  s.add_double("workspace.y_m", 0.8, 0.01, 5.0, "m", "Soft limit: MOVE_TO with y outside [0, y_m] is REFUSED, never clamped");
  s.add_double("motion.speed_m_s", 0.03, 0.001, 1.0, "m/s", "Feed speed used when a command asks for speed 0");
  s.add_double("motion.max_speed_m_s", 0.05, 0.001, 1.0, "m/s", "Commands asking faster are REFUSED; grbl: $110/$111 must allow it");
  s.add_double("motion.settle_dwell_s", 0.3, 0.0, 10.0, "s", "Wall time the gantry must rest after a move before it reports SETTLED (vibration dies out)");
  s.add_double("motion.position_tolerance_m", 0.001, 1e-5, 0.05, "m", "A move COMPLETES only if it stops this close to its target, else FAILED");
  s.add_double("publish.moving_rate_hz", 10.0, 5.0, 100.0, "Hz", "GantryState rate while moving or homing").advanced();
  s.add_double("publish.heartbeat_rate_hz", 1.0, 1.0, 20.0, "Hz", "GantryState rate at rest, so that silence is detectable").advanced();
  s.add_double("sim.start_x_m", 0.4, 0.0, 5.0, "m", "sim: pose at start-up (position known, SETTLED)");
  s.add_double("sim.start_y_m", 0.4, 0.0, 5.0, "m", "sim: pose at start-up (position known, SETTLED)");
  s.add_double("sim.acceleration_m_s2", 0.1, 0.001, 10.0, "m/s^2", "sim: acceleration and deceleration of the trapezoidal profile (physical)");
  s.add_double("sim.speed_up", 1.0, 0.1, 1000.0, "", "sim: simulated time runs this many times faster than the wall clock (1 = real 3 cm/s)");
  s.add_double("sim.homing_duration_s", 2.0, 0.0, 600.0, "s", "sim: physical duration of a homing cycle (ends at 0, 0)");
  s.add_int("sim.seed", 1, 0, 2147483647, "", "sim: seed of the generator behind stall_probability");
  s.add_double("sim.failure.stall_probability", 0.0, 0.0, 1.0, "", "sim failure knob: probability that a move stalls part-way -> FAULT, command FAILED");
  s.add_int("sim.failure.stall_at_move", 0, 0, 1000000, "", "sim failure knob: the Nth accepted move stalls (0 = never)");
  s.add_bool("sim.failure.refuse_moves", false, "sim failure knob: the hardware refuses every MOVE_TO/HOME (REFUSED with a text)");
  s.add_double("sim.failure.silent_after_s", -1.0, -1.0, 1e6, "s", "sim failure knob: stop publishing and answering after this many seconds (-1 = never)");
  s.add_int("sim.failure.lose_position_at_move", 0, 0, 1000000, "", "sim failure knob: after the Nth move the position is lost -> UNKNOWN until HOME (0 = never)");
  s.add_string("grbl.port", "/dev/ttyUSB0", "grbl: serial device (tty or the fake's pty symlink)");
  s.add_int("grbl.baud", 115200, 9600, 230400, "baud", "grbl: serial speed (ignored by a pty)");
  s.add_bool("grbl.reset_on_connect", true, "grbl: no banner within boot_wait_s of opening (board without DTR reset): soft-reset (0x18) for one");
  s.add_double("grbl.boot_wait_s", 2.5, 0.0, 30.0, "s", "grbl: after opening, wait this long for the banner of the reboot that opening an Arduino's port (DTR) causes");
  s.add_string("grbl.startup", "home", "grbl: after the banner, home ($H, needs $22=1) or unlock ($X) or neither; unlock/none leave the position unknown (MPos is 0 after every power-up) unless unlock_x_m/unlock_y_m state it", {"home", "unlock", "none"});
  s.add_double("grbl.unlock_x_m", -1.0, -1.0, 5.0, "m", "grbl: startup unlock/none: the gantry's x as the operator measured it (-1 = unknown: MOVE_TO refused until HOME); needs $20=0");
  s.add_double("grbl.unlock_y_m", -1.0, -1.0, 5.0, "m", "grbl: startup unlock/none: the gantry's y (-1 = unknown)");
  s.add_double("grbl.banner_timeout_s", 5.0, 0.1, 60.0, "s", "grbl: no banner within this -> FAULT");
  s.add_double("grbl.reply_timeout_s", 2.0, 0.05, 60.0, "s", "grbl: a line without ok/error within this is a lost reply -> FAULT");
  s.add_double("grbl.homing_timeout_s", 60.0, 1.0, 600.0, "s", "grbl: $H without ok within this -> FAULT (raised to GRBL's own worst case from $130-$132, $24-$27)");
  s.add_double("grbl.status_period_s", 0.2, 0.02, 2.0, "s", "grbl: period of the '?' status poll (5 Hz)").advanced();
  s.add_double("grbl.status_timeout_s", 1.0, 0.05, 10.0, "s", "grbl: an unanswered '?' older than this is a lost link -> FAULT").advanced();
  s.add_double("grbl.reconnect_period_s", 1.0, 0.0, 60.0, "s", "grbl: port missing or hung up -> FAULT, then try to open it again this often (0 = never)").advanced();
  s.add_bool("grbl.verify_settings", true, "grbl: require $130/$131 >= workspace and $110/$111 >= max speed ($$ is always read: $13, $20, $22, $23, $130/$131 set the frame)");
  return s;
}

ControllerParams controller_params(const config::Config& cfg) {
  ControllerParams p;
  p.workspace_x_m = cfg.get_double("workspace.x_m");
  p.workspace_y_m = cfg.get_double("workspace.y_m");
  p.default_speed_m_s = cfg.get_double("motion.speed_m_s");
  p.max_speed_m_s = cfg.get_double("motion.max_speed_m_s");
  p.settle_dwell_s = cfg.get_double("motion.settle_dwell_s");
  p.position_tolerance_m = cfg.get_double("motion.position_tolerance_m");
  if (p.default_speed_m_s > p.max_speed_m_s) {
    throw config::ConfigError("motion.speed_m_s = " + std::to_string(p.default_speed_m_s) +
                              " exceeds motion.max_speed_m_s = " + std::to_string(p.max_speed_m_s));
  }
  return p;
}

std::unique_ptr<GantryDriver> make_driver(const config::Config& cfg) {
  if (cfg.get_string("driver") == "grbl") {
    GrblParams g;
    g.port = cfg.get_string("grbl.port");
    g.baud = static_cast<int>(cfg.get_int("grbl.baud"));
    g.reset_on_connect = cfg.get_bool("grbl.reset_on_connect");
    g.startup = cfg.get_string("grbl.startup");
    g.boot_wait_s = cfg.get_double("grbl.boot_wait_s");
    g.unlock_x_m = cfg.get_double("grbl.unlock_x_m");
    g.unlock_y_m = cfg.get_double("grbl.unlock_y_m");
    if ((g.unlock_x_m >= 0) != (g.unlock_y_m >= 0)) {
      throw config::ConfigError("grbl.unlock_x_m and grbl.unlock_y_m: state both or neither (-1 = unknown)");
    }
    if (g.startup == "home" && g.unlock_x_m >= 0) {
      throw config::ConfigError("grbl.unlock_x_m/unlock_y_m are for startup unlock or none; with startup home the homing cycle sets the position");
    }
    if (g.unlock_x_m > cfg.get_double("workspace.x_m") || g.unlock_y_m > cfg.get_double("workspace.y_m")) {
      throw config::ConfigError("grbl.unlock_x_m/unlock_y_m lie outside the workspace");
    }
    g.banner_timeout_s = cfg.get_double("grbl.banner_timeout_s");
    g.reply_timeout_s = cfg.get_double("grbl.reply_timeout_s");
    g.homing_timeout_s = cfg.get_double("grbl.homing_timeout_s");
    g.status_period_s = cfg.get_double("grbl.status_period_s");
    g.status_timeout_s = cfg.get_double("grbl.status_timeout_s");
    g.verify_settings = cfg.get_bool("grbl.verify_settings");
    g.reconnect_period_s = cfg.get_double("grbl.reconnect_period_s");
    g.workspace_x_m = cfg.get_double("workspace.x_m");
    g.workspace_y_m = cfg.get_double("workspace.y_m");
    g.max_speed_m_s = cfg.get_double("motion.max_speed_m_s");
    g.position_tolerance_m = cfg.get_double("motion.position_tolerance_m");
    const std::set<int> bauds = {9600, 19200, 38400, 57600, 115200, 230400};
    if (bauds.count(g.baud) == 0) {
      throw config::ConfigError("grbl.baud = " + std::to_string(g.baud) +
                                ": expected one of 9600, 19200, 38400, 57600, 115200, 230400");
    }
    return std::make_unique<GrblGantry>(g);
  }
  SimGantryParams s;
  s.start_x_m = cfg.get_double("sim.start_x_m");
  s.start_y_m = cfg.get_double("sim.start_y_m");
  s.limit_x_m = cfg.get_double("workspace.x_m");
  s.limit_y_m = cfg.get_double("workspace.y_m");
  s.acceleration_m_s2 = cfg.get_double("sim.acceleration_m_s2");
  s.speed_up = cfg.get_double("sim.speed_up");
  s.homing_duration_s = cfg.get_double("sim.homing_duration_s");
  s.seed = static_cast<std::uint64_t>(cfg.get_int("sim.seed"));
  s.stall_probability = cfg.get_double("sim.failure.stall_probability");
  s.stall_at_move = static_cast<int>(cfg.get_int("sim.failure.stall_at_move"));
  s.refuse_moves = cfg.get_bool("sim.failure.refuse_moves");
  s.silent_after_s = cfg.get_double("sim.failure.silent_after_s");
  s.lose_position_at_move = static_cast<int>(cfg.get_int("sim.failure.lose_position_at_move"));
  if (s.start_x_m > s.limit_x_m || s.start_y_m > s.limit_y_m) {
    throw config::ConfigError("sim.start_x_m/start_y_m = (" + std::to_string(s.start_x_m) + ", " +
                              std::to_string(s.start_y_m) + ") outside the workspace");
  }
  return std::make_unique<SimGantry>(s);
}

}  // namespace ipt::actuator
