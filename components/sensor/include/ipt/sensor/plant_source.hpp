// The physics plant as the sim sensor's SignalSource: the transmitter at the gantry pose (plane
// z = 0), the hidden receiver at (plant.receiver_x_m, plant.receiver_y_m) and plant.distal_m below.
// Shared by ipt-sensor (driver sim) and ipt-sysfs-feeder, so both see the same truth.
#pragma once

#include <memory>

#include "ipt/common/config.hpp"
#include "ipt/sensor/sim_sensor.hpp"

namespace ipt::sensor {

// Adds the plant's own keys (link.*, plant.*) and the hidden receiver pose keys to `schema`.
void add_plant_keys(config::Schema& schema);
std::shared_ptr<const SignalSource> make_plant_source(const config::Config& cfg);

}  // namespace ipt::sensor
