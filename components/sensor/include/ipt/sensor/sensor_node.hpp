// ipt-sensor's DDS wiring: TransmitterSample (stream role) out at rate_hz; MeasurementRequest
// (command role, kind SIGNAL_INPUT_CURRENT, our vehicle) in, MeasurementAnswer (command role) out;
// GantryState (state role) in, for the sim driver's pose.
#pragma once

#include "ipt/common/cli.hpp"
#include "ipt/common/config.hpp"

namespace ipt::sensor {

int run_sensor_node(const cli::StandardOptions& options, const config::Config& cfg);

}  // namespace ipt::sensor
