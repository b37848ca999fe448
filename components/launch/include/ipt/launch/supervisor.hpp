// Starts the components of one host as child processes and supervises them.
//
// Each child runs in its own process group (so a terminal's Ctrl-C reaches only the launcher,
// which then stops the children in order) and gets PR_SET_PDEATHSIG=SIGTERM (so a launcher killed
// with SIGKILL does not leave orphans). Its stdout and stderr lines are re-emitted on the
// launcher's stdout and stderr prefixed with "[name] ".
//
// Restart: policy on-failure restarts after a nonzero exit or a death by signal, at most
// max_restarts times in a row, after delay_s doubled per failure in a row (up to max_delay_s); a
// child that ran stable_s before failing gets its budget and first delay back. Liveness: a child
// with watchdog_s > 0 gets NOTIFY_SOCKET/WATCHDOG_USEC as under systemd and is killed (SIGKILL)
// and restarted when no WATCHDOG=1 arrives for watchdog_s (a frozen or hung process). Never after exit 64 (usage), 78 (invalid config) or 127
// (executable not found): restarting cannot fix those.
//
// Stop (SIGINT/SIGTERM to the launcher, or the --until component ended): SIGTERM to every child's
// group, then SIGKILL to whatever is left after the largest stop_timeout_s.
#pragma once

#include <sys/types.h>

#include <map>
#include <string>
#include <vector>

#include <optional>

#include "ipt/launch/manifest.hpp"
#include "ipt/launch/state_dirs.hpp"

namespace ipt::launch {

// Exactly what one child gets: `ipt-launch --dry-run` prints this and start() runs this, so the
// two cannot differ.
struct ChildPlan {
  std::string name;
  std::string host;
  std::vector<std::string> argv;  // argv[0] = resolved executable path (or bare name for PATH)
  // Variables set over the launcher's own environment, in this order, each with where it came
  // from ("manifest", "--domain", "--qos-set").
  std::vector<std::pair<std::string, std::string>> env;
  std::vector<std::string> env_origin;
  std::string config;           // the config file the child gets ("" = its defaults)
  std::string manifest_config;  // the manifest's; differs from `config` after --config-for
  std::vector<std::string> extra_args;  // appended by --arg
  RestartSpec restart;
  double stop_timeout_s{5.0};
  std::optional<RunAs> run_as;   // set: the child takes this user's ids after fork
  std::vector<StateFile> state;  // files it writes, from its config and --set arguments
  std::string cwd;               // non-empty: the child starts in this folder (the site's state folder)
  std::string log_file;          // non-empty: its output is also appended here (the site's log folder)
};

struct SupervisorOptions {
  std::string bin_dir;           // where bare executable names are looked up first
  int domain_id{-1};             // >= 0: passed as --domain N and IPT_DOMAIN_ID to every child
  std::string log_level;         // non-empty: passed as --log-level to every child
  std::string qos_set;           // non-empty: IPT_QOS_SET for every child (over a manifest env)
  std::string until;             // non-empty: stop everything when this component ends for good
  // Non-empty: every child runs as this user (over the manifest's `user`). Only root can switch
  // users: as root an unknown user refuses to start (78), as anyone else a user other than
  // oneself does (78) when asked here, and is ignored with a warning when the manifest asks.
  std::string user;
  std::string cwd;               // the children's folder (relative state paths); empty = ours
  // --site: the site file every child gets as IPT_SITE_FILE; the children start in its state
  // folder (as the units' WorkingDirectory=) and their output is appended to <log_dir>/<name>.log.
  std::string site_file;
  bool chdir_children{false};    // children start in `cwd` (else they inherit the launcher's folder)
  std::string log_dir;           // non-empty: per-child log files
  std::string sysusers_file;     // named in the fix when the user is missing (ipt.sysusers.conf)
  std::map<std::string, std::vector<std::string>> extra_args;  // per component, appended
  std::map<std::string, std::string> config_overrides;         // per component: replaces config
};

class Supervisor {
 public:
  Supervisor(std::vector<ComponentSpec> components, SupervisorOptions options);
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  // argv of a component (argv[0] = resolved executable path or bare name for PATH lookup).
  std::vector<std::string> command_line(const ComponentSpec& c) const;
  // What each child will be started with, overrides (--config-for, --arg, --domain, --qos-set,
  // --log-level) applied, in start order.
  std::vector<ChildPlan> plans() const;
  // Checks (and with `create`, makes) the folders of every child's state files; see state_dirs.hpp.
  StateCheck check_state(bool create) const;

  // Runs until shutdown is requested, the --until component ends, or every component has ended
  // for good. Returns: the --until component's exit code (128 + signal if killed); otherwise 0
  // when every component exited 0 or the launcher was asked to stop, else the first nonzero code.
  int run();

 private:
  struct Child;
  ChildPlan plan(const Child& c) const;
  std::optional<RunAs> resolve_user(const ComponentSpec& c) const;
  void start(Child& c);
  void pump(int timeout_ms);
  void reap();
  void stop_all();
  void emit(Child& c, int stream, bool flush_partial);
  void open_notify_socket();   // when a child has watchdog_s > 0
  void read_notifications();   // WATCHDOG=1 / READY=1 datagrams, by sender pid

  std::vector<Child> children_;
  SupervisorOptions options_;
  int notify_fd_{-1};
  std::string notify_name_;    // "@ipt-launch-...": the children's NOTIFY_SOCKET
};

}  // namespace ipt::launch
