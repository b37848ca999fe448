#include "ipt/common/site.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "ipt/common/config.hpp"

namespace ipt::site {

namespace {

using config::ConfigError;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

int to_int(const std::string& where, const std::string& key, const std::string& v, int lo, int hi) {
  if (v.empty() || v.size() > 9 || v.find_first_not_of("0123456789") != std::string::npos) {
    throw ConfigError(where + ": " + key + " '" + v + "': expected an integer " + std::to_string(lo) + ".." +
                      std::to_string(hi));
  }
  const int n = std::stoi(v);
  if (n < lo || n > hi) {
    throw ConfigError(where + ": " + key + " " + v + " is out of range " + std::to_string(lo) + ".." + std::to_string(hi));
  }
  return n;
}

// Names: letters, digits, '-', '_', '.'; no spaces or shell/YAML specials.
void check_name(const std::string& where, const std::string& key, const std::string& v) {
  if (v.empty()) throw ConfigError(where + ": " + key + " is empty");
  for (char ch : v) {
    const auto c = static_cast<unsigned char>(ch);
    if (!(std::isalnum(c) || ch == '-' || ch == '_' || ch == '.')) {
      throw ConfigError(where + ": " + key + " '" + v + "': expected letters, digits, '-', '_' or '.' only");
    }
  }
}

void check_dir(const std::string& where, const std::string& key, const std::string& v) {
  if (v.empty() || v.front() != '/') throw ConfigError(where + ": " + key + " '" + v + "': expected an absolute folder");
  if (v.find_first_of(" \t\"'$`\\") != std::string::npos) {
    throw ConfigError(where + ": " + key + " '" + v + "': spaces, quotes, '$', '`' and '\\' are not allowed");
  }
}

}  // namespace

std::vector<std::pair<std::string, std::string>> Site::env() const {
  std::vector<std::pair<std::string, std::string>> out{
      {"IPT_SITE_FILE", path},
      {"IPT_DOMAIN_ID", std::to_string(domain_id)},
      {"IPT_QOS_SET", qos_set},
      {"IPT_DS_PORT", std::to_string(ds_port)},
      {"IPT_DS_ID", std::to_string(ds_id)},
      {"IPT_STATE_DIR", state_dir},
  };
  if (!ds_address.empty()) out.emplace_back("IPT_DS_ADDRESS", ds_address);
  if (!vehicle_id.empty()) out.emplace_back("IPT_VEHICLE_ID", vehicle_id);
  if (!log_dir.empty()) out.emplace_back("IPT_LOG_DIR", log_dir);
  if (!sec_dir.empty()) out.emplace_back("IPT_SEC_DIR", sec_dir);
  return out;
}

std::string ipv4_error(const std::string& address) {
  in_addr a{};
  if (address.empty()) return "empty";
  if (address.find_first_not_of("0123456789.") != std::string::npos || inet_pton(AF_INET, address.c_str(), &a) != 1) {
    return "'" + address + "' is not a dotted IPv4 address";
  }
  return {};
}

std::string route_error(const std::string& address, int port) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(port));
  if (inet_pton(AF_INET, address.c_str(), &to.sin_addr) != 1) return "not an IPv4 address";
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return std::string("socket: ") + std::strerror(errno);
  // connect() on a UDP socket only picks the route and source address; nothing is sent.
  const int rc = connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  const int err = errno;
  close(fd);
  return rc == 0 ? std::string() : std::string(std::strerror(err));
}

bool is_local_address(const std::string& address) {
  if (address == "0.0.0.0") return true;
  in_addr want{};
  if (inet_pton(AF_INET, address.c_str(), &want) != 1) return false;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return false;
  bool found = false;
  for (const ifaddrs* i = list; i != nullptr && !found; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    found = reinterpret_cast<const sockaddr_in*>(i->ifa_addr)->sin_addr.s_addr == want.s_addr;
  }
  freeifaddrs(list);
  return found;
}

Site parse(const std::string& text, const std::string& origin) {
  Site s;
  s.path = origin;
  std::set<std::string> seen;
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string where = origin + ":" + std::to_string(line_no);
    const std::string line = trim(raw);
    if (line.empty() || line.front() == '#') continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError(where + ": expected KEY=VALUE, got '" + line + "'");
    const std::string key = line.substr(0, eq);
    std::string value = line.substr(eq + 1);
    if (key.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") != std::string::npos) {
      throw ConfigError(where + ": '" + key + "' is not a variable name (KEY=VALUE, no spaces around '=')");
    }
    if (value.size() >= 2 && (value.front() == '"' || value.front() == '\'') && value.back() == value.front()) {
      value = value.substr(1, value.size() - 2);
    } else if (value.find_first_of(" \t\"'#") != std::string::npos) {
      throw ConfigError(where + ": " + key + ": the value '" + value + "' needs quotes (or has a stray quote or '#')");
    }
    if (!seen.insert(key).second) throw ConfigError(where + ": " + key + " is given twice");
    if (key == "IPT_DOMAIN_ID") {
      s.domain_id = to_int(where, key, value, 0, 232);
    } else if (key == "IPT_QOS_SET") {
      for (char ch : value) {
        const auto c = static_cast<unsigned char>(ch);
        if (!(std::islower(c) || std::isdigit(c) || ch == '_')) {
          throw ConfigError(where + ": " + key + " '" + value + "': expected lower-case letters, digits and _ only");
        }
      }
      s.qos_set = value;
    } else if (key == "IPT_DS_ADDRESS") {
      if (const std::string e = ipv4_error(value); !e.empty()) throw ConfigError(where + ": " + key + ": " + e);
      s.ds_address = value;
    } else if (key == "IPT_DS_PORT") {
      s.ds_port = to_int(where, key, value, 1, 65535);
    } else if (key == "IPT_DS_ID") {
      s.ds_id = to_int(where, key, value, 0, 255);
    } else if (key == "IPT_VEHICLE_ID") {
      check_name(where, key, value);
      s.vehicle_id = value;
    } else if (key == "IPT_STATE_DIR") {
      check_dir(where, key, value);
      s.state_dir = value;
    } else if (key == "IPT_LOG_DIR") {
      check_dir(where, key, value);
      s.log_dir = value;
    } else if (key == "IPT_SEC_DIR") {
      check_dir(where, key, value);
      s.sec_dir = value;
    } else {
      throw ConfigError(where + ": unknown key " + key +
                        " (known: IPT_DOMAIN_ID, IPT_QOS_SET, IPT_DS_ADDRESS, IPT_DS_PORT, IPT_DS_ID, "
                        "IPT_VEHICLE_ID, IPT_STATE_DIR, IPT_LOG_DIR, IPT_SEC_DIR)");
    }
  }
  if (s.qos_set == "field" && s.ds_address.empty()) {
    throw ConfigError(origin + ": IPT_DS_ADDRESS is not set: QoS set 'field' needs the discovery server's address "
                      "(the fleet host's address on the field network)");
  }
  return s;
}

Site load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("site file " + path + ": cannot be read (" + std::strerror(errno) + ")");
  std::stringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

}  // namespace ipt::site
