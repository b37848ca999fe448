// The real current monitor on the inverter's DC input, read from Linux sysfs:
//  - hwmon: <root>/hwmonN/ whose `name` file matches (e.g. ina226, ina238); current_file
//    (curr1_input, mA) and voltage_file (in1_input, mV), integers as the kernel writes them;
//  - iio:   <root>/iio:deviceN/ whose `name` matches; <channel>_raw * <channel>_scale gives mA
//    (current) and mV (voltage), the IIO ABI units; an optional <channel>_offset is added to raw.
// The root is configurable so tests point it at a temp folder. Missing device or files,
// non-numeric content and absurd values are reported as a failed Reading with the file path in
// the text; the device is looked up again after a failure (hot-plug, driver reload).
#pragma once

#include <optional>
#include <string>

#include "ipt/sensor/sensor_driver.hpp"

namespace ipt::sensor {

struct HwmonParams {
  std::string mode{"hwmon"};                // "hwmon" | "iio"
  std::string root{"/sys/class/hwmon"};     // iio: /sys/bus/iio/devices
  std::string device_name{"ina226"};        // content of the device's `name` file
  std::string current_file{"curr1_input"};  // hwmon: mA; iio: channel prefix, e.g. in_current3
  std::string voltage_file{"in1_input"};    // hwmon: mV; iio: e.g. in_voltage1
  double current_scale{1.0};                // extra factor on the current (shunt not as the driver assumes)
  double max_abs_current_a{50.0};           // plausibility limit
  double max_abs_voltage_v{100.0};
};

class HwmonSensor final : public SensorDriver {
 public:
  explicit HwmonSensor(HwmonParams params);
  const char* name() const override { return params_.mode == "iio" ? "iio" : "hwmon"; }
  Reading read(std::int64_t now_ns) override;

  // The device directory found last, empty if none.
  const std::string& device_dir() const { return device_dir_; }

 private:
  std::optional<std::string> find_device(std::string& error) const;
  // Reads one sysfs value in the file's own unit (mA / mV).
  std::optional<double> read_value(const std::string& stem, std::string& error) const;

  HwmonParams params_;
  std::string device_dir_;
};

// Reads a whole small sysfs file and parses one number (integer or decimal, surrounding
// whitespace allowed). Errors name the path and the offending content.
std::optional<double> read_number_file(const std::string& path, std::string& error);

}  // namespace ipt::sensor
