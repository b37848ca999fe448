// The kinematic twin of the gantry: straight moves with a trapezoidal speed profile inside soft
// limits, a homing cycle, and documented failure knobs so tests can break it on purpose.
//
// Time: the twin runs `speed_up` times faster than the wall clock (speed, acceleration and homing
// all scale), so a simulated mission at the real 3 cm/s finishes in seconds. Reported speeds are
// wall-clock rates (physical speed x speed_up) so that pose/time stamps stay consistent.
#pragma once

#include <cstdint>
#include <random>

#include "ipt/actuator/gantry_driver.hpp"
#include "ipt/actuator/motion_profile.hpp"

namespace ipt::actuator {

struct SimGantryParams {
  double start_x_m{0.4};
  double start_y_m{0.4};
  double limit_x_m{0.8};           // soft limits of the twin itself: [0, limit]
  double limit_y_m{0.8};
  double acceleration_m_s2{0.1};   // physical
  double speed_up{1.0};            // sim-time / wall-time
  double homing_duration_s{2.0};   // physical time of a homing cycle
  // Failure knobs (documented in the shipped YAML).
  double stall_probability{0.0};   // per move: stalls part-way -> FAULT
  int stall_at_move{0};            // the Nth accepted move stalls (0 = never)
  bool refuse_moves{false};        // every move is refused by the "hardware"
  double silent_after_s{-1.0};     // stop answering/publishing after this wall time (<0 = never)
  int lose_position_at_move{0};    // after the Nth move the position is lost -> UNKNOWN (0 = never)
  std::uint64_t seed{1};
};

class SimGantry final : public GantryDriver {
 public:
  explicit SimGantry(SimGantryParams params);

  const char* name() const override { return "sim"; }
  void start(double now_s) override;
  DriverReply move_to(double x_m, double y_m, double speed_m_s, double now_s) override;
  DriverReply home(double now_s) override;
  void stop(double now_s) override;
  DriverReply reset(double now_s) override;
  DriverStatus update(double now_s) override;

 private:
  double sim_time(double now_s) const { return (now_s - start_wall_s_) * p_.speed_up; }

  SimGantryParams p_;
  std::mt19937_64 rng_;
  double start_wall_s_{0.0};
  DriverStatus st_;
  LinearMove move_;
  bool moving_{false};
  bool homing_{false};
  double homing_end_sim_s_{0.0};
  int moves_accepted_{0};
  double stall_fraction_{-1.0};  // fraction of the current move where it stalls, <0 = no stall
  bool lose_after_this_move_{false};
};

}  // namespace ipt::actuator
