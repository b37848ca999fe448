// The one seam between ipt-sensor and the transmitter's current/voltage monitor: a real Linux
// hwmon/IIO device (hwmon_sensor.hpp) or its plant-based twin (sim_sensor.hpp), picked by the
// config string `driver`. One narrow call: read the DC input current and voltage now.
#pragma once

#include <cstdint>
#include <string>

namespace ipt::sensor {

struct Reading {
  bool ok{false};
  double input_current_a{0.0};  // DC input current I_in of the inverter, A
  double input_voltage_v{0.0};  // DC input voltage V_in, V
  std::int64_t time_ns{0};      // when the value was taken (ns since epoch)
  std::string error;            // why there is no reading (ok == false)
};

class SensorDriver {
 public:
  SensorDriver() = default;
  virtual ~SensorDriver() = default;
  SensorDriver(const SensorDriver&) = delete;
  SensorDriver& operator=(const SensorDriver&) = delete;

  virtual const char* name() const = 0;  // "sim" | "hwmon" | "iio": TransmitterSample.driver
  // Never throws for bad hardware data: ok == false and `error` says what is wrong.
  virtual Reading read(std::int64_t now_ns) = 0;
};

}  // namespace ipt::sensor
