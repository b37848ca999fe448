// ipt-node-sim wiring: config schema, the node's two radio backends and the DDS side (GantryState
// tells where the transmitter is; TransmitterSample whether it is on).
#pragma once

#include "ipt/common/cli.hpp"
#include "ipt/common/config.hpp"
#include "ipt/node_sim/sim_node.hpp"

namespace ipt::node_sim {

config::Schema node_sim_schema();
RadioParams radio_params(const config::Config& cfg);
UploadParams upload_params(const config::Config& cfg);
BatteryParams battery_params(const config::Config& cfg);
SeedParams seed_params(const config::Config& cfg);

int run_node_sim(const cli::Context& ctx);

}  // namespace ipt::node_sim
