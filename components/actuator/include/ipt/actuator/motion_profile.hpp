// A straight-line move with a trapezoidal (or triangular) speed profile: the kinematics shared by
// the simulated gantry and the fake GRBL controller.
#pragma once

#include <algorithm>
#include <cmath>

namespace ipt::actuator {

class LinearMove {
 public:
  LinearMove() = default;
  // From (x0, y0) to (x1, y1) starting at t0_s, cruising at speed (> 0) with acceleration (> 0).
  LinearMove(double x0, double y0, double x1, double y1, double speed, double accel, double t0_s)
      : x0_(x0), y0_(y0), x1_(x1), y1_(y1), t0_(t0_s), accel_(accel) {
    length_ = std::hypot(x1 - x0, y1 - y0);
    // Triangular profile when the move is too short to reach cruise speed.
    vmax_ = std::min(speed, std::sqrt(accel * length_));
    t_acc_ = vmax_ > 0 ? vmax_ / accel : 0.0;
    const double d_acc = 0.5 * accel * t_acc_ * t_acc_;
    t_cruise_ = vmax_ > 0 ? std::max(0.0, (length_ - 2.0 * d_acc) / vmax_) : 0.0;
    duration_ = 2.0 * t_acc_ + t_cruise_;
  }

  double length() const { return length_; }
  double duration_s() const { return duration_; }
  bool done(double t_s) const { return t_s - t0_ >= duration_; }

  // Distance travelled along the line at time t.
  double distance(double t_s) const {
    const double t = std::clamp(t_s - t0_, 0.0, duration_);
    if (t < t_acc_) return 0.5 * accel_ * t * t;
    const double d_acc = 0.5 * accel_ * t_acc_ * t_acc_;
    if (t < t_acc_ + t_cruise_) return d_acc + vmax_ * (t - t_acc_);
    const double td = duration_ - t;
    return length_ - 0.5 * accel_ * td * td;
  }
  double speed(double t_s) const {
    const double t = t_s - t0_;
    if (t <= 0 || t >= duration_) return 0.0;
    if (t < t_acc_) return accel_ * t;
    if (t < t_acc_ + t_cruise_) return vmax_;
    return accel_ * (duration_ - t);
  }
  void position(double t_s, double& x, double& y) const {
    if (length_ <= 0) {
      x = x1_;
      y = y1_;
      return;
    }
    const double f = distance(t_s) / length_;
    x = x0_ + f * (x1_ - x0_);
    y = y0_ + f * (y1_ - y0_);
  }

 private:
  double x0_{0}, y0_{0}, x1_{0}, y1_{0}, t0_{0}, accel_{1};
  double length_{0}, vmax_{0}, t_acc_{0}, t_cruise_{0}, duration_{0};
};

}  // namespace ipt::actuator
