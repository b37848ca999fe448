// Every parameter of ipt-actuator, declared once, and the factory that turns a validated Config
// into the driver chosen by `driver` (sim | grbl).
#pragma once

#include <memory>

#include "ipt/actuator/gantry_controller.hpp"
#include "ipt/actuator/gantry_driver.hpp"
#include "ipt/common/config.hpp"

namespace ipt::actuator {

config::Schema actuator_schema();
ControllerParams controller_params(const config::Config& cfg);
// Throws config::ConfigError for combinations the schema cannot express.
std::unique_ptr<GantryDriver> make_driver(const config::Config& cfg);

}  // namespace ipt::actuator
