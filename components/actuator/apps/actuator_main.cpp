// ipt-actuator: takes GantryCommand, drives the gantry (driver sim | grbl), publishes GantryState.
#include "ipt/actuator/actuator_config.hpp"
#include "ipt/actuator/actuator_node.hpp"
#include "ipt/common/cli.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::actuator::actuator_schema();
  ipt::cli::Program prog("ipt-actuator", "Gantry actuator: GantryCommand in, GantryState out", &schema);
  std::string driver;
  prog.app().add_option("--driver", driver, "Override the config key `driver` (sim | grbl)");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    if (!driver.empty()) cfg.set_from_text("driver", driver);
    return ipt::actuator::run_actuator_node(ctx.options, cfg);
  });
}
