// ipt-bridge: buried-node telemetry bridge (serial LoRa modem or ChirpStack MQTT <-> DDS).
#include "ipt/bridge/bridge_app.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::bridge::bridge_schema();
  ipt::cli::Program program("ipt-bridge",
                            "Telemetry bridge: node radio frames -> ReceiverSample/NodeStatus/NodeData on "
                            "DDS, NodeDataAck -> ack frames; custody of unacknowledged data on disk",
                            &schema);
  return program.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    return ipt::bridge::run_bridge(ipt::cli::Context{ctx.options, cfg});
  });
}
