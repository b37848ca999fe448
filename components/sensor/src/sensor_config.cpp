#include "ipt/sensor/sensor_config.hpp"

#include <cstdint>

#include "ipt/sensor/hwmon_sensor.hpp"
#include "ipt/sensor/plant_source.hpp"

namespace ipt::sensor {

config::Schema sensor_schema() {
  config::Schema s;
  s.add_string("vehicle_id", "vehicle-1", "Vehicle carrying the transmitter: key of TransmitterSample; requests for other vehicles are ignored");
  s.add_string("responder_id", "sensor-1", "MeasurementAnswer.responder_id of this instance");
  s.add_string("driver", "sim", "Current monitor: sim (plant twin) or hwmon (Linux hwmon/IIO sysfs)", {"sim", "hwmon"});
  s.add_double("rate_hz", 20.0, 1.0, 1000.0, "Hz", "Sampling and TransmitterSample publish rate");
  s.add_double("measurement.max_window_s", 10.0, 0.05, 120.0, "s", "MeasurementRequests with a longer window_s are REJECTED");
  s.add_int("measurement.min_samples", 2, 1, 100000, "", "Fewer good samples in the window -> MEASUREMENT_UNAVAILABLE");
  s.add_double("log_throttle_s", 5.0, 0.1, 3600.0, "s", "A repeating read error is logged at most once per this period").advanced();
  s.add_double("sim.noise_a", 0.0, 0.0, 1.0, "A", "sim: extra Gaussian noise (sd) on I_in, on top of plant.noise.current_sd_a");
  s.add_double("sim.offset_a", 0.0, -10.0, 10.0, "A", "sim failure knob: constant bias added to I_in");
  s.add_double("sim.dropout_probability", 0.0, 0.0, 1.0, "", "sim failure knob: probability that one read fails (no sample published)");
  s.add_double("sim.stuck_after_s", -1.0, -1.0, 1e6, "s", "sim failure knob: the value freezes this many s after start (-1 = never)");
  s.add_double("sim.silent_after_s", -1.0, -1.0, 1e6, "s", "sim failure knob: every read fails this many s after start: no samples, UNAVAILABLE answers (-1 = never)");
  s.add_int("sim.seed", 1, 0, 2147483647, "", "sim: seed of the generator behind noise and dropouts");
  s.add_string("hwmon.mode", "hwmon", "hwmon: <root>/hwmonN/curr1_input (mA), in1_input (mV); iio: <root>/iio:deviceN/<ch>_raw * <ch>_scale", {"hwmon", "iio"});
  s.add_string("hwmon.root", "/sys/class/hwmon", "Sysfs folder holding the devices (iio: /sys/bus/iio/devices; tests: a temp folder)");
  s.add_string("hwmon.device_name", "ina226", "Content of the device's `name` file (ina226, ina238, ina219, ...)");
  s.add_string("hwmon.current_file", "curr1_input", "hwmon: current file in mA; iio: channel prefix such as in_current3");
  s.add_string("hwmon.voltage_file", "in1_input", "hwmon: bus voltage file in mV; iio: channel prefix such as in_voltage1");
  s.add_double("hwmon.current_scale", 1.0, 1e-6, 1e6, "", "Correction factor on the current (shunt differs from the driver's)").advanced();
  s.add_double("hwmon.max_abs_current_a", 50.0, 0.001, 1e4, "A", "Readings beyond this are rejected as implausible").advanced();
  s.add_double("hwmon.max_abs_voltage_v", 100.0, 0.001, 1e4, "V", "Readings beyond this are rejected as implausible").advanced();
  add_plant_keys(s);
  return s;
}

DeskParams desk_params(const config::Config& cfg) {
  DeskParams d;
  d.max_window_s = cfg.get_double("measurement.max_window_s");
  d.min_samples = static_cast<std::uint32_t>(cfg.get_int("measurement.min_samples"));
  return d;
}

std::unique_ptr<SensorDriver> make_driver(const config::Config& cfg,
                                          std::function<std::optional<GantryPose>()> pose) {
  if (cfg.get_string("driver") == "hwmon") {
    HwmonParams h;
    h.mode = cfg.get_string("hwmon.mode");
    h.root = cfg.get_string("hwmon.root");
    h.device_name = cfg.get_string("hwmon.device_name");
    h.current_file = cfg.get_string("hwmon.current_file");
    h.voltage_file = cfg.get_string("hwmon.voltage_file");
    h.current_scale = cfg.get_double("hwmon.current_scale");
    h.max_abs_current_a = cfg.get_double("hwmon.max_abs_current_a");
    h.max_abs_voltage_v = cfg.get_double("hwmon.max_abs_voltage_v");
    return std::make_unique<HwmonSensor>(h);
  }
  SimSensorParams p;
  p.noise_a = cfg.get_double("sim.noise_a");
  p.offset_a = cfg.get_double("sim.offset_a");
  p.dropout_probability = cfg.get_double("sim.dropout_probability");
  p.stuck_after_s = cfg.get_double("sim.stuck_after_s");
  p.silent_after_s = cfg.get_double("sim.silent_after_s");
  p.seed = static_cast<std::uint64_t>(cfg.get_int("sim.seed"));
  return std::make_unique<SimSensor>(make_plant_source(cfg), std::move(pose), p);
}

}  // namespace ipt::sensor
