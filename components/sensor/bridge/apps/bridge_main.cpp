// ipt-bridge: buried-node telemetry bridge (serial LoRa modem or ChirpStack MQTT <-> DDS).
#include "ipt/bridge/bridge_app.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::bridge::bridge_schema();
  ipt::cli::Program program("ipt-bridge",
                            "Telemetry bridge: node radio frames -> ReceiverSample/NodeStatus/NodeData on "
                            "DDS, NodeDataAck -> ack frames; custody of unacknowledged data on disk",
                            &schema);
  std::vector<std::string> overrides;
  program.app().add_option("--set", overrides, "Override one config key: --set transport.backend=mqtt (repeatable)");
  return program.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    for (const std::string& kv : overrides) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw ipt::config::ConfigError("--set '" + kv + "': expected KEY=VALUE");
      cfg.set_from_text(kv.substr(0, eq), kv.substr(eq + 1));
    }
    return ipt::bridge::run_bridge(ipt::cli::Context{ctx.options, cfg});
  });
}
