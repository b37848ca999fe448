// ipt-node-sim: a simulated buried soil-sensor node speaking the field radio protocol.
#include "ipt/common/cli.hpp"
#include "ipt/node_sim/node_sim_app.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::node_sim::node_sim_schema();
  ipt::cli::Program program("ipt-node-sim",
                            "Simulated buried node: battery, stored soil readings, lossy duty-cycled radio "
                            "(serial modem pty or ChirpStack MQTT)",
                            &schema);
  return program.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    return ipt::node_sim::run_node_sim(ipt::cli::Context{ctx.options, cfg});
  });
}
