// The plant-based twin of the current monitor. It reads the IPT plant at the latest gantry pose
// (from GantryState) against a hidden receiver pose from its config, and adds documented failure
// knobs. All randomness comes from one generator seeded by sim.seed.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <random>

#include "ipt/sensor/sensor_driver.hpp"

namespace ipt::sensor {

// Ground truth seen by the twin: the signal for a transmitter held at (x, y) in the gantry frame.
// Implemented by the physics plant (plant_source.hpp); tests may plug in a simple function.
class SignalSource {
 public:
  virtual ~SignalSource() = default;
  // One sample of I_in (A), with the plant's own sensor noise drawn from `rng`.
  virtual double input_current_a(double tx_x_m, double tx_y_m, std::mt19937_64& rng) const = 0;
  virtual double input_voltage_v() const = 0;
};

struct GantryPose {
  double x_m{0.0};
  double y_m{0.0};
};

struct SimSensorParams {
  double noise_a{0.0};               // extra Gaussian noise on I_in, A (sd)
  double offset_a{0.0};              // failure knob: constant bias added to I_in, A
  double dropout_probability{0.0};   // failure knob: each read fails with this probability
  double stuck_after_s{-1.0};        // failure knob: value frozen after this many s (<0 never)
  double silent_after_s{-1.0};       // failure knob: every read fails after this many s (<0 never)
  std::uint64_t seed{1};
};

class SimSensor final : public SensorDriver {
 public:
  // `pose` returns the latest gantry pose, or nullopt while none has been received.
  SimSensor(std::shared_ptr<const SignalSource> source, std::function<std::optional<GantryPose>()> pose,
            SimSensorParams params);
  const char* name() const override { return "sim"; }
  Reading read(std::int64_t now_ns) override;

 private:
  std::shared_ptr<const SignalSource> source_;
  std::function<std::optional<GantryPose>()> pose_;
  SimSensorParams p_;
  std::mt19937_64 rng_;
  std::int64_t start_ns_{0};
  bool stuck_{false};
  Reading stuck_value_;
};

}  // namespace ipt::sensor
