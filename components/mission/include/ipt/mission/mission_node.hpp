// ipt-mission's DDS wiring: MissionCommand in, MissionStatus out, and every peer watched.
//
//   reads   MissionCommand (command), GantryState (state), AlignmentEstimate (state),
//           TransmitterSample (stream), ReceiverSample (stream), MeasurementAnswer (command),
//           NodeStatus (state), NodeData (field link)
//   writes  MissionStatus (state), AlignmentControl (command), GantryCommand (command; STOP on
//           abort, sweep moves), MeasurementRequest (command; sweeps), NodeDataAck (command)
#pragma once

#include "ipt/common/cli.hpp"

namespace ipt::mission {

int run_mission_node(const cli::StandardOptions& options, const config::Config& cfg);

}  // namespace ipt::mission
