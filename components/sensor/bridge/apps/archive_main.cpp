// ipt-node-archive: the fleet side's store of node readings (each once) and their acknowledger.
#include "ipt/bridge/bridge_app.hpp"

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::bridge::archive_schema();
  ipt::cli::Program program("ipt-node-archive",
                            "Fleet-side node data archive: stores every NodeData reading once (SQLite) and "
                            "answers each sample with NodeDataAck",
                            &schema);
  return program.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    return ipt::bridge::run_archive(ipt::cli::Context{ctx.options, cfg});
  });
}
