#include "ipt/launch/manifest.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <fstream>
#include <set>
#include <sstream>

namespace ipt::launch {

namespace fs = std::filesystem;
using config::ConfigError;

namespace {

const std::set<std::string> kComponentKeys{"name",    "executable", "args",    "config",
                                           "profiles", "host",       "restart", "env",
                                           "stop_timeout_s", "user", "watchdog_s"};
const std::set<std::string> kRestartKeys{"policy", "max_restarts", "delay_s", "max_delay_s", "stable_s"};

[[noreturn]] void fail(const std::string& where, const std::string& key, const std::string& value,
                       const std::string& expected) {
  throw ConfigError(where + ": key '" + key + "' = '" + value + "': expected " + expected);
}

std::string scalar(const YAML::Node& n, const std::string& where, const std::string& key) {
  if (!n.IsScalar()) fail(where, key, YAML::Dump(n), "a string");
  return n.as<std::string>();
}

double number(const YAML::Node& n, const std::string& where, const std::string& key, double lo,
              double hi) {
  const std::string text = scalar(n, where, key);
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || v < lo || v > hi) {
    fail(where, key, text, "a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

std::string resolve_path(const std::string& p, const std::string& dir) {
  if (p.empty()) return p;
  fs::path path(p);
  if (path.is_relative()) path = fs::path(dir) / path;
  return path.lexically_normal().string();
}

void apply_restart(const YAML::Node& n, const std::string& where, RestartSpec& r) {
  if (!n.IsMap()) fail(where, "restart", YAML::Dump(n), "a map {policy, max_restarts, delay_s, max_delay_s, stable_s}");
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (kRestartKeys.count(k) == 0) fail(where, "restart." + k, YAML::Dump(kv.second), "one of policy, max_restarts, delay_s, max_delay_s, stable_s");
  }
  if (n["policy"]) {
    const std::string p = scalar(n["policy"], where, "restart.policy");
    if (p == "never") r.policy = RestartPolicy::kNever;
    else if (p == "on-failure") r.policy = RestartPolicy::kOnFailure;
    else fail(where, "restart.policy", p, "never | on-failure");
  }
  if (n["max_restarts"]) r.max_restarts = static_cast<int>(number(n["max_restarts"], where, "restart.max_restarts", 0, 1000));
  if (n["delay_s"]) r.delay_s = number(n["delay_s"], where, "restart.delay_s", 0.0, 3600.0);
  if (n["max_delay_s"]) r.max_delay_s = number(n["max_delay_s"], where, "restart.max_delay_s", 0.0, 3600.0);
  if (n["stable_s"]) r.stable_s = number(n["stable_s"], where, "restart.stable_s", 0.1, 86400.0);
  if (r.max_delay_s < r.delay_s) {
    fail(where, "restart.max_delay_s", std::to_string(r.max_delay_s), "at least restart.delay_s (" + std::to_string(r.delay_s) + ")");
  }
}

void apply_env(const YAML::Node& n, const std::string& where, const std::string& dir,
               std::map<std::string, std::string>& env) {
  if (!n.IsMap()) fail(where, "env", YAML::Dump(n), "a map of NAME: value");
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (!std::regex_match(k, std::regex("[A-Za-z_][A-Za-z0-9_]*"))) fail(where, "env." + k, k, "an environment variable name");
    env[k] = expand_vars(scalar(kv.second, where, "env." + k), dir);
  }
}

// Fills `c` from map `n` (a component entry or the defaults block).
void apply(const YAML::Node& n, const std::string& where, const std::string& dir, bool is_defaults,
           ComponentSpec& c) {
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (kComponentKeys.count(k) == 0 || (is_defaults && (k == "name" || k == "executable" || k == "args"))) {
      fail(where, k, YAML::Dump(kv.second),
           is_defaults ? "one of profiles, host, restart, env, stop_timeout_s, config, user, watchdog_s"
                       : "one of name, executable, args, config, profiles, host, restart, env, stop_timeout_s, user, watchdog_s");
    }
  }
  if (n["name"]) c.name = scalar(n["name"], where, "name");
  if (n["executable"]) c.executable = expand_vars(scalar(n["executable"], where, "executable"), dir);
  if (n["args"]) {
    if (!n["args"].IsSequence()) fail(where, "args", YAML::Dump(n["args"]), "a list of strings");
    c.args.clear();
    for (const auto& a : n["args"]) c.args.push_back(expand_vars(scalar(a, where, "args[]"), dir));
  }
  if (n["config"]) c.config = resolve_path(expand_vars(scalar(n["config"], where, "config"), dir), dir);
  if (n["profiles"]) c.profiles = resolve_path(expand_vars(scalar(n["profiles"], where, "profiles"), dir), dir);
  if (n["host"]) c.host = expand_vars(scalar(n["host"], where, "host"), dir);
  if (n["restart"]) apply_restart(n["restart"], where, c.restart);
  if (n["env"]) apply_env(n["env"], where, dir, c.env);
  if (n["user"]) {
    c.user = expand_vars(scalar(n["user"], where, "user"), dir);
    if (!std::regex_match(c.user, std::regex("[a-z_][a-z0-9_-]*[$]?")) || c.user.size() > 32) {
      fail(where, "user", c.user, "a user name ([a-z_][a-z0-9_-]*, at most 32 characters)");
    }
  }
  if (n["stop_timeout_s"]) c.stop_timeout_s = number(n["stop_timeout_s"], where, "stop_timeout_s", 0.1, 600.0);
  if (n["watchdog_s"]) {
    c.watchdog_s = number(n["watchdog_s"], where, "watchdog_s", 0.0, 3600.0);
    if (c.watchdog_s > 0 && c.watchdog_s < 0.5) fail(where, "watchdog_s", std::to_string(c.watchdog_s), "0 (off) or at least 0.5 s");
  }
}

}  // namespace

std::string expand_vars(const std::string& text, const std::string& manifest_dir) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    if (text.compare(i, 2, "${") != 0) {
      out += text[i++];
      continue;
    }
    const std::size_t close = text.find('}', i);
    if (close == std::string::npos) throw ConfigError("unterminated ${ in '" + text + "'");
    std::string body = text.substr(i + 2, close - i - 2);
    std::string def;
    bool has_def = false;
    if (const auto p = body.find(":-"); p != std::string::npos) {
      def = body.substr(p + 2);
      body = body.substr(0, p);
      has_def = true;
    }
    if (body == "MANIFEST_DIR") {
      out += manifest_dir;
    } else if (const char* v = std::getenv(body.c_str()); v != nullptr && *v != '\0') {
      out += v;
    } else if (has_def) {
      out += def;
    } else {
      throw ConfigError("variable ${" + body + "} used in '" + text + "' is not set and has no ${" + body + ":-default}");
    }
    i = close + 1;
  }
  return out;
}

const ComponentSpec* Manifest::find(const std::string& name) const {
  for (const auto& c : components) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

std::vector<std::string> Manifest::hosts() const {
  std::vector<std::string> h;
  for (const auto& c : components) {
    if (std::find(h.begin(), h.end(), c.host) == h.end()) h.push_back(c.host);
  }
  return h;
}

const char* to_string(RestartPolicy policy) {
  return policy == RestartPolicy::kNever ? "never" : "on-failure";
}

Manifest load_manifest_string(const std::string& yaml_text, const std::string& dir,
                              const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw ConfigError(origin + ": expected a map with 'components'");
  for (const auto& kv : root) {
    const std::string k = kv.first.as<std::string>();
    if (k != "version" && k != "defaults" && k != "components") {
      fail(origin, k, YAML::Dump(kv.second), "one of version, defaults, components");
    }
  }
  if (root["version"] && number(root["version"], origin, "version", 1, 1) != 1) {
    fail(origin, "version", YAML::Dump(root["version"]), "1");
  }
  ComponentSpec base;
  if (root["defaults"]) {
    if (!root["defaults"].IsMap()) fail(origin, "defaults", YAML::Dump(root["defaults"]), "a map");
    apply(root["defaults"], origin + ": defaults", dir, true, base);
  }
  const YAML::Node comps = root["components"];
  if (!comps || !comps.IsSequence() || comps.size() == 0) {
    fail(origin, "components", comps ? YAML::Dump(comps) : "<missing>", "a non-empty list of components");
  }
  Manifest m;
  m.path = origin;
  m.dir = dir;
  const std::regex name_re("[a-z0-9_-]{1,32}");
  for (std::size_t i = 0; i < comps.size(); ++i) {
    const std::string where = origin + ": components[" + std::to_string(i) + "]";
    if (!comps[i].IsMap()) fail(where, "", YAML::Dump(comps[i]), "a map");
    ComponentSpec c = base;
    apply(comps[i], where, dir, false, c);
    if (!std::regex_match(c.name, name_re)) fail(where, "name", c.name, "1-32 characters of [a-z0-9_-]");
    if (m.find(c.name) != nullptr) fail(where, "name", c.name, "a name not used by another component");
    if (c.executable.empty()) fail(where + " (" + c.name + ")", "executable", "", "an executable name or path");
    m.components.push_back(std::move(c));
  }
  return m;
}

Manifest load_manifest_file(const std::string& path) {
  std::error_code ec;
  const fs::path abs = fs::absolute(path, ec);
  if (!fs::is_regular_file(abs, ec)) throw ConfigError("manifest '" + path + "' is not a readable file");
  std::ifstream in(abs);
  std::stringstream ss;
  ss << in.rdbuf();
  return load_manifest_string(ss.str(), abs.parent_path().lexically_normal().string(), path);
}

}  // namespace ipt::launch
