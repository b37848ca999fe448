// ipt-bridge and ipt-node-archive wiring: config schemas, radio backends, DDS.
#pragma once

#include "ipt/common/cli.hpp"
#include "ipt/common/config.hpp"

namespace ipt::bridge {

config::Schema bridge_schema();
int run_bridge(const cli::Context& ctx);

// The fleet side's store of node data: takes NodeData, keeps each (node, record_id) once in
// SQLite, and answers every sample (new or duplicate) with a NodeDataAck.
config::Schema archive_schema();
int run_archive(const cli::Context& ctx);

}  // namespace ipt::bridge
