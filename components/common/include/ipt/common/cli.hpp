// The command-line convention shared by every executable.
//
//   --help, --version        print and exit 0
//   --config FILE            YAML config validated against the component's Schema
//   --profiles FILE          Fast DDS XML profiles (default: $FASTRTPS_DEFAULT_PROFILES_FILE or
//                            deploy/qos/profiles.xml next to the install)
//   --qos-set NAME           profile set of that file: "" (default: one host) or e.g. "field"
//                            (multi-host, discovery server); env IPT_QOS_SET
//   --log-level LEVEL        trace | debug | info | warn | error | off
//   --domain N               DDS domain id (default 0 or $IPT_DOMAIN_ID)
//   --site FILE              the deployment's site file (ipt/common/site.hpp; env IPT_SITE_FILE):
//                            domain, QoS set, discovery server, vehicle id; flags win over it
//   --print-config           print every parameter (default, range, unit) as YAML, exit 0
//   --set KEY=VALUE          override one config key after the file (repeatable, validated)
//
// Exit codes follow sysexits.h: 64 bad arguments, 78 invalid config, 70 internal error.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ipt/common/config.hpp"

namespace ipt::cli {

constexpr int kExitOk = 0;
constexpr int kExitUsage = 64;     // EX_USAGE
constexpr int kExitSoftware = 70;  // EX_SOFTWARE
constexpr int kExitConfig = 78;    // EX_CONFIG

struct StandardOptions {
  std::string config_path;    // empty: defaults only
  std::string profiles_path;  // resolved profiles file (may be empty if none found)
  std::string qos_set;        // profile set in that file ("" = default); see ipt::dds::Participant
  std::string log_level{"info"};
  int domain_id{0};
  std::string site_path;      // --site / IPT_SITE_FILE; empty: none
};

struct Context {
  const StandardOptions& options;
  const config::Config& config;
};

class Program {
 public:
  // `schema` may be null for tools without a config file; it must outlive the Program.
  Program(std::string name, std::string description, const config::Schema* schema = nullptr);

  CLI::App& app() { return *app_; }
  const std::string& name() const { return name_; }

  // Parses, sets up logging, loads and validates config, then calls `body`.
  int run(int argc, char** argv, const std::function<int(const Context&)>& body);

 private:
  std::string name_;
  const config::Schema* schema_;
  std::unique_ptr<CLI::App> app_;
  StandardOptions options_;
  std::vector<std::string> overrides_;  // --set KEY=VALUE, applied in order after the file
  bool print_config_{false};
  std::string site_vehicle_id_;         // the site file's IPT_VEHICLE_ID (empty: none)
};

// Resolves the profiles file: explicit path, else $FASTRTPS_DEFAULT_PROFILES_FILE, else the
// repository's deploy/qos/profiles.xml found relative to the executable.
std::string resolve_profiles_path(const std::string& explicit_path);

}  // namespace ipt::cli
