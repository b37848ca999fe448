#include "ipt/common/cli.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

#include "ipt/common/log.hpp"
#include "ipt/common/site.hpp"

#ifndef IPT_VERSION_STRING
#define IPT_VERSION_STRING "0.0.0"
#endif

namespace ipt::cli {

namespace fs = std::filesystem;

namespace {
// Empty when `v` is a valid QoS set name (lower-case letters, digits and _), else why not.
std::string qos_set_error(const std::string& v) {
  for (char ch : v) {
    const auto c = static_cast<unsigned char>(ch);
    if (!(std::islower(c) || std::isdigit(c) || ch == '_')) {
      return "'" + v + "': expected lower-case letters, digits and _ only";
    }
  }
  return {};
}
}  // namespace

std::string resolve_profiles_path(const std::string& explicit_path) {
  if (!explicit_path.empty()) return explicit_path;
  if (const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE"); env && *env) return env;
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    // build/bin/ipt-x -> ../../deploy/qos/profiles.xml ; install prefix/bin -> ../share/ipt/...
    for (const fs::path& cand : {exe.parent_path() / "../../deploy/qos/profiles.xml",
                                 exe.parent_path() / "../share/ipt/qos/profiles.xml"}) {
      if (fs::exists(cand, ec)) return fs::weakly_canonical(cand, ec).string();
    }
  }
#ifdef IPT_SOURCE_DIR
  // Out-of-tree build directories: fall back to the checkout the binary was built from.
  const fs::path src = fs::path(IPT_SOURCE_DIR) / "deploy/qos/profiles.xml";
  if (fs::exists(src, ec)) return src.string();
#endif
  return "";
}

Program::Program(std::string name, std::string description, const config::Schema* schema)
    : name_(std::move(name)), schema_(schema), app_(std::make_unique<CLI::App>(description, name_)) {
  app_->set_version_flag("--version", std::string(name_) + " " + IPT_VERSION_STRING);
  if (schema_ != nullptr) {
    app_->add_option("--config", options_.config_path, "YAML configuration file")
        ->check(CLI::ExistingFile);
    app_->add_flag("--print-config", print_config_,
                   "Print every parameter with its default, range and unit as commented YAML, then exit");
    app_->add_option("--set", overrides_,
                     "Override one config key after the file, e.g. --set gantry.speed_m_s=0.05 (repeatable)");
  }
  app_->add_option("--profiles", options_.profiles_path, "Fast DDS XML profiles file")
      ->check(CLI::ExistingFile);
  if (const char* env = std::getenv("IPT_QOS_SET"); env && *env) options_.qos_set = env;
  app_->add_option("--qos-set", options_.qos_set,
                   "Profile set of the profiles file: empty = one host, field = multi-host (env IPT_QOS_SET)")
      ->check(CLI::Validator([](std::string& v) { return qos_set_error(v); }, "NAME"));
  app_->add_option("--log-level", options_.log_level, "trace|debug|info|warn|error|off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  if (const char* env = std::getenv("IPT_DOMAIN_ID"); env && *env) {
    options_.domain_id = std::atoi(env);
  }
  app_->add_option("--domain", options_.domain_id, "DDS domain id (env IPT_DOMAIN_ID)")
      ->check(CLI::Range(0, 232));
  if (const char* env = std::getenv("IPT_SITE_FILE"); env && *env) options_.site_path = env;
  app_->add_option("--site", options_.site_path,
                   "Site file (KEY=VALUE: domain, QoS set, discovery server, vehicle id, state and log "
                   "folders; deploy/site.env) read before the config; flags win over it (env IPT_SITE_FILE)");
}

int Program::run(int argc, char** argv, const std::function<int(const Context&)>& body) {
  try {
    app_->parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app_->exit(e);  // --help / --version: prints, exit 0
  } catch (const CLI::ParseError& e) {
    std::cerr << name_ << ": " << e.what() << "\n"
              << "Run with --help for usage.\n";
    return kExitUsage;
  }
  try {
    log::setup(name_, options_.log_level);
  } catch (const std::exception& e) {
    std::cerr << name_ << ": " << e.what() << "\n";
    return kExitUsage;
  }
  if (!options_.site_path.empty()) {
    // The deployment's shared settings: over the environment, under this command line's flags.
    try {
      const site::Site st = site::load_file(options_.site_path);
      if (app_->count("--domain") == 0) options_.domain_id = st.domain_id;
      if (app_->count("--qos-set") == 0) options_.qos_set = st.qos_set;
      site_vehicle_id_ = st.vehicle_id;
      for (const auto& [k, v] : st.env()) setenv(k.c_str(), v.c_str(), 1);
      setenv("IPT_DOMAIN_ID", std::to_string(options_.domain_id).c_str(), 1);
      setenv("IPT_QOS_SET", options_.qos_set.c_str(), 1);
      spdlog::debug("site file {}: domain {}, QoS set '{}', discovery server {}:{}", st.path, options_.domain_id,
                    options_.qos_set, st.ds_address.empty() ? "-" : st.ds_address, st.ds_port);
    } catch (const config::ConfigError& e) {
      spdlog::critical("invalid config: {}", e.what());
      return kExitConfig;
    }
  }
  options_.profiles_path = resolve_profiles_path(options_.profiles_path);
  if (const std::string err = qos_set_error(options_.qos_set); !err.empty()) {
    // CLI11's check above covers the option (and names it even when parsing fails for another
    // reason); this one covers the environment, which CLI11 never checks.
    std::cerr << name_ << ": QoS set (--qos-set or IPT_QOS_SET) " << err << "\n";
    return kExitUsage;
  }
  if (!options_.qos_set.empty() && !options_.profiles_path.empty()) {
    // A QoS set the file does not define would only fail later, at the first participant.
    std::ifstream in(options_.profiles_path);
    const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string wanted = "profile_name=\"" + options_.qos_set + ":ipt_participant\"";
    if (xml.find(wanted) == std::string::npos) {
      spdlog::critical("invalid config: --qos-set '{}': {} has no participant profile '{}:ipt_participant'",
                       options_.qos_set, options_.profiles_path, options_.qos_set);
      return kExitConfig;
    }
  }

  static const config::Schema kEmpty;
  const config::Schema& schema = schema_ ? *schema_ : kEmpty;
  std::optional<config::Config> cfg;
  try {
    cfg = options_.config_path.empty() ? config::Config::defaults(schema)
                                       : config::Config::load_file(schema, options_.config_path);
    // The site's vehicle is every component's vehicle_id, unless --set says otherwise.
    if (!site_vehicle_id_.empty() && schema.find("vehicle_id") != nullptr) cfg->set_from_text("vehicle_id", site_vehicle_id_);
    for (const std::string& kv : overrides_) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw config::ConfigError("--set '" + kv + "': expected KEY=VALUE");
      cfg->set_from_text(kv.substr(0, eq), kv.substr(eq + 1));
    }
  } catch (const config::ConfigError& e) {
    spdlog::critical("invalid config: {}", e.what());
    return kExitConfig;
  }
  if (print_config_) {
    std::cout << schema.to_yaml();
    return kExitOk;
  }
  try {
    return body(Context{options_, *cfg});
  } catch (const config::ConfigError& e) {
    spdlog::critical("invalid config: {}", e.what());
    return kExitConfig;
  } catch (const std::exception& e) {
    spdlog::critical("fatal: {}", e.what());
    return kExitSoftware;
  }
}

}  // namespace ipt::cli
