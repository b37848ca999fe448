// ipt-sensor: samples the transmitter's DC input (driver sim | hwmon), publishes
// TransmitterSample and answers MeasurementRequest.
#include "ipt/common/cli.hpp"
#include "ipt/sensor/sensor_config.hpp"
#include "ipt/sensor/sensor_node.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::sensor::sensor_schema();
  ipt::cli::Program prog("ipt-sensor", "Transmitter current/voltage sensor: TransmitterSample and MeasurementAnswer", &schema);
  std::string driver;
  std::vector<std::string> overrides;
  prog.app().add_option("--driver", driver, "Override the config key `driver` (sim | hwmon)");
  prog.app().add_option("--set", overrides, "Override one config key: --set hwmon.root=/tmp/hw (repeatable)");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    if (!driver.empty()) cfg.set_from_text("driver", driver);
    for (const std::string& kv : overrides) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw ipt::config::ConfigError("--set '" + kv + "': expected KEY=VALUE");
      cfg.set_from_text(kv.substr(0, eq), kv.substr(eq + 1));
    }
    return ipt::sensor::run_sensor_node(ctx.options, cfg);
  });
}
