// Every parameter of ipt-sensor, declared once, and the factory for the driver named by `driver`.
#pragma once

#include <functional>
#include <memory>
#include <optional>

#include "ipt/common/config.hpp"
#include "ipt/sensor/measurement_desk.hpp"
#include "ipt/sensor/sim_sensor.hpp"

namespace ipt::sensor {

config::Schema sensor_schema();
DeskParams desk_params(const config::Config& cfg);
// `pose` feeds the sim driver with the latest gantry pose (unused by hwmon).
std::unique_ptr<SensorDriver> make_driver(const config::Config& cfg,
                                          std::function<std::optional<GantryPose>()> pose);

}  // namespace ipt::sensor
