// ipt-node-archive: the fleet side's store of node readings (each once) and their acknowledger.
#include "ipt/bridge/bridge_app.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::bridge::archive_schema();
  ipt::cli::Program program("ipt-node-archive",
                            "Fleet-side node data archive: stores every NodeData reading once (SQLite) and "
                            "answers each sample with NodeDataAck",
                            &schema);
  std::vector<std::string> overrides;
  program.app().add_option("--set", overrides, "Override one config key: --set archive.path=/tmp/a.sqlite (repeatable)");
  return program.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    for (const std::string& kv : overrides) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw ipt::config::ConfigError("--set '" + kv + "': expected KEY=VALUE");
      cfg.set_from_text(kv.substr(0, eq), kv.substr(eq + 1));
    }
    return ipt::bridge::run_archive(ipt::cli::Context{ctx.options, cfg});
  });
}
