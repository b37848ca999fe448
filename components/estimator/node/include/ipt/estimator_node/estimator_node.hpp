// The ipt-estimator DDS wiring: topics in, AlignmentLoop, topics out.
//
//   reads   AlignmentControl (command), GantryState (state), MeasurementAnswer (command),
//           TransmitterSample (stream, only used for sensing on the move)
//   writes  GantryCommand (command), MeasurementRequest (command), AlignmentEstimate (state),
//           ParticleCloud (stream)
// Samples for another vehicle_id are dropped where they arrive.
#pragma once

#include <memory>
#include <string>

#include "ipt/common/config.hpp"
#include "ipt/common/cli.hpp"

namespace ipt::estimator::node {

// Runs until shutdown is requested; returns the process exit code.
int run_estimator_node(const cli::StandardOptions& options, const config::Config& cfg);

}  // namespace ipt::estimator::node
