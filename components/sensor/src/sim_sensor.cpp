#include "ipt/sensor/sim_sensor.hpp"

#include <fmt/format.h>

namespace ipt::sensor {

SimSensor::SimSensor(std::shared_ptr<const SignalSource> source,
                     std::function<std::optional<GantryPose>()> pose, SimSensorParams params)
    : source_(std::move(source)), pose_(std::move(pose)), p_(params), rng_(params.seed) {}

Reading SimSensor::read(std::int64_t now_ns) {
  if (start_ns_ == 0) start_ns_ = now_ns;
  const double age_s = static_cast<double>(now_ns - start_ns_) * 1e-9;
  Reading r;
  r.time_ns = now_ns;
  if (p_.silent_after_s >= 0 && age_s > p_.silent_after_s) {
    r.error = fmt::format("sim sensor silent after {} s (failure knob silent_after_s)", p_.silent_after_s);
    return r;
  }
  // Draw the dropout and the noise on every read so the random sequence does not depend on the
  // failure knobs (same seed => same noise whatever the dropout probability).
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  const double drop = u(rng_);
  const double noise = n(rng_);
  if (stuck_) {
    Reading s = stuck_value_;
    s.time_ns = now_ns;
    return s;
  }
  const std::optional<GantryPose> pose = pose_();
  if (!pose) {
    r.error = "no GantryState received yet: gantry pose unknown";
    return r;
  }
  if (drop < p_.dropout_probability) {
    r.error = "sample dropped (failure knob dropout_probability)";
    return r;
  }
  r.input_current_a = source_->input_current_a(pose->x_m, pose->y_m, rng_) + p_.offset_a + p_.noise_a * noise;
  r.input_voltage_v = source_->input_voltage_v();
  r.ok = true;
  if (p_.stuck_after_s >= 0 && age_s >= p_.stuck_after_s) {
    stuck_ = true;
    stuck_value_ = r;
  }
  return r;
}

}  // namespace ipt::sensor
