// ipt-actuator's DDS wiring: GantryCommand (command role) in, GantryState (state role) out.
// GantryState is published on every change, at publish.moving_rate_hz while moving or homing and
// at publish.heartbeat_rate_hz at rest, so a silent actuator is detectable by its readers.
#pragma once

#include <string>

#include "ipt/common/cli.hpp"
#include "ipt/common/config.hpp"

namespace ipt::actuator {

// Runs until shutdown is requested; returns the process exit code.
int run_actuator_node(const cli::StandardOptions& options, const config::Config& cfg);

}  // namespace ipt::actuator
