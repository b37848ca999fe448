// A launch manifest: which component runs on which host, with which executable, config, profiles
// file, environment and restart policy. One YAML file per deployment (deploy/sim-local.yaml,
// deploy/field-*.yaml); ipt-launch starts the components of one host from it.
//
//   version: 1
//   defaults:                          # optional; every component inherits these
//     host: local
//     profiles: qos/profiles.xml       # Fast DDS XML profiles, relative to the manifest's folder
//     stop_timeout_s: 5                # SIGTERM -> SIGKILL grace, s
//     restart: {policy: never, max_restarts: 0, delay_s: 1}
//     env: {FOO: bar}
//   components:
//     - name: actuator                 # [a-z0-9_-]+, unique; prefixes every log line
//       executable: ipt-actuator       # bare name: --bin-dir, then PATH; with '/': relative path
//       args: [--driver, sim]          # appended after --config/--profiles/--domain
//       config: configs/actuator-sim.yaml
//       host: local
//       restart: {policy: on-failure, max_restarts: 3, delay_s: 1}
//       env: {IPT_SIM_SPEEDUP: "10"}
//       user: ipt                      # when the launcher runs as root: the child runs as this user
//                                      # (uid, gid, its groups + dialout), like the units' User=ipt
//
// Strings may use ${VAR} or ${VAR:-default} (from the launcher's environment) and ${MANIFEST_DIR}.
// Relative config/profiles paths are resolved against the manifest's folder. Invalid manifests
// throw config::ConfigError naming the component, key, value and what was expected.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "ipt/common/config.hpp"

namespace ipt::launch {

enum class RestartPolicy {
  kNever,      // an exit is final
  kOnFailure,  // restart after a nonzero exit or a signal, up to max_restarts; never after exit 78/64
};

struct RestartSpec {
  RestartPolicy policy{RestartPolicy::kNever};
  int max_restarts{0};
  double delay_s{1.0};       // first delay; doubled after each failure in a row, up to max_delay_s
  double max_delay_s{30.0};
  double stable_s{60.0};     // a child that ran this long before failing gets its full budget back
};

struct ComponentSpec {
  std::string name;
  std::string executable;
  std::vector<std::string> args;
  std::string config;    // absolute after loading, empty = component defaults
  std::string profiles;  // absolute after loading, empty = component's own resolution
  std::string host{"local"};
  RestartSpec restart;
  std::map<std::string, std::string> env;
  double stop_timeout_s{5.0};
  // > 0: the child must send sd_notify WATCHDOG=1 (or READY=1) at least this often, as a unit's
  // WatchdogSec= asks; the launcher gives it NOTIFY_SOCKET and WATCHDOG_USEC, and kills (SIGKILL)
  // and restarts a child that falls silent (frozen, hung loop). Armed by the child's first
  // notification, so a slow start (GRBL homing before READY) is not a freeze. 0: no check.
  double watchdog_s{0.0};
  std::string user;  // empty = the launcher's own user; see SupervisorOptions::user
};

struct Manifest {
  std::string path;  // the file it was read from
  std::string dir;   // its folder (absolute)
  std::vector<ComponentSpec> components;

  const ComponentSpec* find(const std::string& name) const;
  std::vector<std::string> hosts() const;
};

// Expands ${VAR}, ${VAR:-default} and ${MANIFEST_DIR}; an unset variable without default throws.
std::string expand_vars(const std::string& text, const std::string& manifest_dir);

Manifest load_manifest_file(const std::string& path);
Manifest load_manifest_string(const std::string& yaml_text, const std::string& dir,
                              const std::string& origin = "<string>");

const char* to_string(RestartPolicy policy);

}  // namespace ipt::launch
