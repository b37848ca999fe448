// ipt-sensor: samples the transmitter's DC input (driver sim | hwmon), publishes
// TransmitterSample and answers MeasurementRequest.
#include "ipt/common/cli.hpp"
#include "ipt/sensor/sensor_config.hpp"
#include "ipt/sensor/sensor_node.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::sensor::sensor_schema();
  ipt::cli::Program prog("ipt-sensor", "Transmitter current/voltage sensor: TransmitterSample and MeasurementAnswer", &schema);
  std::string driver;
  prog.app().add_option("--driver", driver, "Override the config key `driver` (sim | hwmon)");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    if (!driver.empty()) cfg.set_from_text("driver", driver);
    return ipt::sensor::run_sensor_node(ctx.options, cfg);
  });
}
