// The site file: what one deployment's hosts share, in one place (issue 16).
//
//   /etc/ipt/site.env       (deploy/site.env is the example; docs/field-link.md the procedure)
//     IPT_DOMAIN_ID=0           DDS domain, 0..232
//     IPT_QOS_SET=field         profile set of profiles.xml (default field: discovery server, no multicast)
//     IPT_DS_ADDRESS=10.77.0.4  the discovery server's IPv4 address (the fleet host); required by set field
//     IPT_DS_PORT=11811         its UDP port
//     IPT_DS_ID=0               its id (GUID prefix 44.53.<id>.5f.45.50.52.4f.53.49.4d.41)
//     IPT_VEHICLE_ID=vehicle-1  the vehicle of this deployment: config key vehicle_id of every component
//     IPT_STATE_DIR=/var/lib/ipt  folder of the components' state (their relative paths)
//     IPT_LOG_DIR=/var/log/ipt    ipt-launch appends each component's output to <name>.log here
//     IPT_SEC_DIR=...            DDS-Security folder of set "secure" (optional)
//
// The syntax is the common subset of systemd's EnvironmentFile= and POSIX sh: KEY=VALUE lines,
// '#' comments, blank lines, a value optionally in "..." or '...'. The units read it with
// EnvironmentFile=, the discovery-server wrapper and the tests parse it as text, every ipt
// executable takes it with --site FILE (or IPT_SITE_FILE) and ipt-launch hands it to each child.
// An unknown key, a key given twice or a bad value is a ConfigError naming the file, line and key.
// No DDS headers here.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace ipt::site {

struct Site {
  std::string path;            // where it was read from
  int domain_id{0};
  std::string qos_set{"field"};
  std::string ds_address;      // empty: not given (set "field" then refuses to start)
  int ds_port{11811};
  int ds_id{0};
  std::string vehicle_id;      // empty: each component's config decides
  std::string state_dir{"/var/lib/ipt"};
  std::string log_dir;         // empty: no log files (the launcher's own output only)
  std::string sec_dir;         // empty: not given
  // Every key as the process environment gets it (IPT_DOMAIN_ID=..., ...), given or defaulted.
  std::vector<std::pair<std::string, std::string>> env() const;
};

// Parses the text of a site file; `origin` names it in errors. Throws config::ConfigError.
Site parse(const std::string& text, const std::string& origin);
// Reads and parses `path`. Throws config::ConfigError (also when it cannot be read).
Site load_file(const std::string& path);

// Empty when `address` is a dotted IPv4 address, else why not.
std::string ipv4_error(const std::string& address);
// Empty when a datagram to address:port can leave this host (there is a route to it; connect()
// of a UDP socket, nothing is sent), else the reason, e.g. "Network is unreachable".
std::string route_error(const std::string& address, int port);
// True when `address` is assigned to one of this host's interfaces (or is 0.0.0.0).
bool is_local_address(const std::string& address);

}  // namespace ipt::site
