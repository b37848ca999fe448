// The real current monitor on the inverter's DC input, read from Linux sysfs:
//  - hwmon: <root>/hwmonN/ whose `name` file matches (e.g. ina238, ina226); current_file
//    (curr1_input, mA) and voltage_file (in1_input, mV), integers as the kernel writes them;
//  - iio:   <root>/iio:deviceN/ whose `name` matches; (<ch>_raw + offset) * scale gives mA
//    (current) and mV (voltage), the IIO ABI units. Scale and offset are the channel's own
//    <ch>_scale / <ch>_offset, else the type's shared one (in_voltage_scale, in_current_offset...),
//    as Documentation/ABI/testing/sysfs-bus-iio defines them (the per-channel file overrides the
//    shared one). No scale at all is an error; no offset means 0.
// Which device: hwmon/IIO numbers follow probe order and change between boots, so a device is
// picked by name and, when more than one carries that name, by a stable selector:
//  - device_path: the device's own sysfs folder, e.g. /sys/bus/i2c/devices/1-0040 (its
//    hwmon/hwmonN child, or its iio:deviceN child in iio mode), or
//  - i2c_bus + i2c_address: the candidate whose resolved sysfs path passes through the I2C device
//    folder <bus>-<addr as 4 hex digits> (the kernel's I2C client name, e.g. 1-0040).
// Several devices of the name and no selector is an error naming every candidate, never a pick.
// shunt_resistor_uohm > 0 (hwmon mode) writes the kernel's own `shunt_resistor` attribute (µΩ;
// drivers/hwmon/ina2xx.c) when it differs, so curr1_input and power1_input are both right; a
// driver without that attribute (ina238: device-tree `shunt-resistor` only) is an error saying so.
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
  std::string device_path;                  // stable selector: the device's sysfs folder (empty: none)
  int i2c_bus{-1};                          // stable selector: I2C bus number (-1: none)
  int i2c_address{-1};                      // and 7-bit address (-1: none)
  std::string current_file{"curr1_input"};  // hwmon: mA; iio: channel prefix, e.g. in_current3
  std::string voltage_file{"in1_input"};    // hwmon: mV; iio: e.g. in_voltage1
  long shunt_resistor_uohm{0};              // > 0: written to the kernel's shunt_resistor (hwmon)
  double current_scale{1.0};                // extra factor on the current (no shunt attribute)
  double max_abs_current_a{50.0};           // plausibility limit
  double max_abs_voltage_v{100.0};
};

class HwmonSensor final : public SensorDriver {
 public:
  // Throws std::invalid_argument for contradictory parameters (both selectors, half a selector,
  // an address outside 0x03..0x77, a shunt with iio).
  explicit HwmonSensor(HwmonParams params);
  const char* name() const override { return params_.mode == "iio" ? "iio" : "hwmon"; }
  Reading read(std::int64_t now_ns) override;

  // The device directory found last, empty if none.
  const std::string& device_dir() const { return device_dir_; }

 private:
  std::optional<std::string> find_device(std::string& error) const;
  bool apply_shunt(const std::string& dir, std::string& error) const;
  // Reads one sysfs value in the file's own unit (mA / mV).
  std::optional<double> read_value(const std::string& stem, std::string& error) const;

  HwmonParams params_;
  std::string device_dir_;
};

// Reads a whole small sysfs file and parses one number (integer or decimal, surrounding
// whitespace allowed). Errors name the path and the offending content.
std::optional<double> read_number_file(const std::string& path, std::string& error);

// The IIO ABI's shared attribute stem of a channel: in_voltage1 -> in_voltage,
// in_voltage0-voltage1 -> in_voltage-voltage, in_current3 -> in_current (digits removed).
std::string iio_shared_stem(const std::string& channel);

}  // namespace ipt::sensor
