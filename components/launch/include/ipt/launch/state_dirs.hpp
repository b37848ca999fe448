// The folders the components of one host write their state into, checked (and created when the
// launcher can) before any child starts, and the service user the children run as.
//
// systemd makes /var/lib/ipt for the units (StateDirectory=ipt); on the launcher path nothing did,
// and ipt-node-archive died 10 times with exit 70 ("cannot open database") before the launcher
// gave up. Now the launcher reads, from each component's config file and its `--set KEY=VALUE`
// arguments, the keys that name a file the component writes (state_file_keys()), and for each
// folder: creates it when it is missing and the launcher may (mode 0750; when the launcher is
// root, owned by the user the children run as, else by `ipt` if that user exists, like
// deploy/systemd/ipt.tmpfiles.conf), then checks that the children's user can write in it (and
// the file itself when it exists). Anything else is refused with exit 78 and the exact command
// that fixes it.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

namespace ipt::launch {

// A user the children run as (setgroups/setgid/setuid after fork, as systemd's User= does).
struct RunAs {
  std::string name;
  uid_t uid{0};
  gid_t gid{0};
  std::string group;            // name of gid
  std::vector<gid_t> groups;    // supplementary: the user's groups plus dialout when it exists
  std::string home;
};

// The user `name` from the password database, or nullopt when there is none.
std::optional<RunAs> lookup_user(const std::string& name);
// The user the launcher runs as (its real uid).
RunAs current_user();

struct StateFile {
  std::string component;
  std::string key;     // e.g. archive.path
  std::string file;    // absolute (relative values are relative to the launcher's folder)
  std::string origin;  // "<config file>" or "--set"
};

// Config keys whose value is a file a component writes: store.path (ipt-bridge, ipt-node-sim),
// archive.path (ipt-node-archive), history.path and http.port_file (ipt-fleet),
// transport.serial_link (ipt-node-sim), fleet.truth_path (ipt-fleet-sim), state.path (ipt-mission).
const std::vector<std::string>& state_file_keys();

// The state files of one component: its config file's values of state_file_keys(), then any
// `--set KEY=VALUE` / `--set=KEY=VALUE` in argv (the last one wins, as in the components). Empty
// values (a key turned off) are skipped; a config file that cannot be read or parsed gives none
// (the component itself refuses it with 78).
std::vector<StateFile> state_files(const std::string& component, const std::string& config_file,
                                   const std::vector<std::string>& argv, const std::string& cwd);

struct StateCheck {
  std::vector<std::string> notes;     // what is (or would be) created, what is fine
  std::vector<std::string> problems;  // each names the component, key, folder and the fix
};

// Checks the folder of every state file, creating missing ones when `create` (else only says
// whether it would). `writer` is the user the component runs as; `owner` the owner given to
// folders the launcher creates while root (nullopt: left to root).
StateCheck check_state_dirs(const std::vector<StateFile>& files, const RunAs& writer,
                            const std::optional<RunAs>& owner, bool create);

}  // namespace ipt::launch
