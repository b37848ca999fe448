#include "ipt/sensor/sensor_config.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>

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
  s.add_string("hwmon.mode", "hwmon", "hwmon: <root>/hwmonN/curr1_input (mA), in1_input (mV); iio: <root>/iio:deviceN/(<ch>_raw + offset) * scale, scale/offset per channel else the shared in_voltage_scale/in_current_scale", {"hwmon", "iio"});
  s.add_string("hwmon.root", "/sys/class/hwmon", "Sysfs folder holding the devices (iio: /sys/bus/iio/devices; tests: a temp folder)");
  s.add_string("hwmon.device_name", "ina226", "Content of the device's `name` file (ina238, ina226, ina219, ...)");
  s.add_string("hwmon.device_path", "", "Stable selector: the device's sysfs folder, e.g. /sys/bus/i2c/devices/1-0040 (its hwmon/hwmonN or iio:deviceN child is read); empty: by name under root");
  s.add_int("hwmon.i2c_bus", -1, -1, 1023, "", "Stable selector with hwmon.i2c_address: the I2C bus number (the 1 of /dev/i2c-1); -1: not used");
  s.add_string("hwmon.i2c_address", "", "Stable selector with hwmon.i2c_bus: the 7-bit address in hex, e.g. 0x40; empty: not used");
  s.add_string("hwmon.current_file", "curr1_input", "hwmon: current file in mA; iio: channel prefix such as in_current3");
  s.add_string("hwmon.voltage_file", "in1_input", "hwmon: bus voltage file in mV; iio: channel prefix such as in_voltage1");
  s.add_int("hwmon.shunt_resistor_uohm", 0, 0, 2147483647, "uohm", "hwmon: written to the kernel's <dev>/shunt_resistor (ina2xx driver) at start so curr1_input and power1_input are right; 0: leave the kernel's value");
  s.add_double("hwmon.current_scale", 1.0, 1e-6, 1e6, "", "Factor on the current where the kernel cannot be told the shunt (ina238 without a device-tree shunt-resistor, an amplifier before an IIO ADC); does not correct power1_input").advanced();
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
    h.device_path = cfg.get_string("hwmon.device_path");
    h.i2c_bus = static_cast<int>(cfg.get_int("hwmon.i2c_bus"));
    const std::string addr = cfg.get_string("hwmon.i2c_address");
    if (!addr.empty()) {
      const bool hex = addr.size() > 2 && addr.size() <= 4 && addr[0] == '0' && (addr[1] == 'x' || addr[1] == 'X') &&
                       addr.find_first_not_of("0123456789abcdefABCDEF", 2) == std::string::npos;
      if (!hex) {
        throw config::ConfigError("hwmon.i2c_address: '" + addr + "' is not a hex I2C address such as 0x40");
      }
      h.i2c_address = static_cast<int>(std::stol(addr.substr(2), nullptr, 16));
    }
    h.current_file = cfg.get_string("hwmon.current_file");
    h.shunt_resistor_uohm = static_cast<long>(cfg.get_int("hwmon.shunt_resistor_uohm"));
    h.voltage_file = cfg.get_string("hwmon.voltage_file");
    h.current_scale = cfg.get_double("hwmon.current_scale");
    h.max_abs_current_a = cfg.get_double("hwmon.max_abs_current_a");
    h.max_abs_voltage_v = cfg.get_double("hwmon.max_abs_voltage_v");
    try {
      return std::make_unique<HwmonSensor>(h);
    } catch (const std::invalid_argument& e) {
      throw config::ConfigError(e.what());
    }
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
