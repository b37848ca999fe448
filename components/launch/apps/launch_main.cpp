// ipt-launch: starts and supervises the components of one host from a launch manifest.
//   ipt-launch deploy/sim-local.yaml [--host local] [--until mission] [--domain 30]
//              [--only a,b | --exclude a,b] [--config-for NAME=FILE] [--arg NAME=ARG] [--user NAME]
//              [--site /etc/ipt/site.env] [--dry-run]
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "ipt/common/cli.hpp"
#include "ipt/common/site.hpp"
#include "ipt/launch/manifest.hpp"
#include "ipt/launch/supervisor.hpp"

namespace {

ipt::config::Schema launch_schema() {
  ipt::config::Schema s;
  s.add_string("host", "local", "Host whose components this launcher starts (overridden by --host)");
  s.add_string("bin_dir", "", "Folder searched first for bare executable names; empty = the launcher's own folder");
  return s;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : text) {
    if (ch == sep) {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// "NAME=VALUE" -> (NAME, VALUE); throws CLI-style usage errors as ConfigError-free runtime errors.
std::pair<std::string, std::string> name_value(const std::string& text, const char* flag) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw CLI::ValidationError(flag, "expected NAME=VALUE, got '" + text + "'");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

// `text` quoted for a POSIX shell when it needs it.
std::string shell_quote(const std::string& text) {
  if (!text.empty() && text.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                              "0123456789_-+=/.,:@%") == std::string::npos) {
    return text;
  }
  std::string out = "'";
  for (char ch : text) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

// --dry-run: what each child will really get, overrides applied, and a command line that runs it.
void print_plan(const ipt::launch::ChildPlan& p) {
  std::cout << p.name << " (host " << p.host << ")\n";
  std::cout << "  run:     ";
  if (!p.env.empty()) {
    std::cout << "env";
    for (const auto& [k, v] : p.env) std::cout << " " << shell_quote(k + "=" + v);
    std::cout << " ";
  }
  for (std::size_t i = 0; i < p.argv.size(); ++i) std::cout << (i ? " " : "") << shell_quote(p.argv[i]);
  std::cout << "\n";
  std::cout << "  config:  " << (p.config.empty() ? "(none: the component's defaults)" : p.config);
  if (p.config != p.manifest_config) {
    std::cout << "  (--config-for; the manifest's "
              << (p.manifest_config.empty() ? "has none" : "was " + p.manifest_config) << ")";
  }
  std::cout << "\n";
  for (std::size_t i = 0; i < p.env.size(); ++i) {
    std::cout << "  env:     " << p.env[i].first << "=" << p.env[i].second << "  (" << p.env_origin[i] << ")\n";
  }
  if (!p.cwd.empty()) std::cout << "  folder:  " << p.cwd << "  (IPT_STATE_DIR of the site file)\n";
  if (!p.log_file.empty()) std::cout << "  log:     " << p.log_file << "  (IPT_LOG_DIR of the site file)\n";
  if (!p.extra_args.empty()) {
    std::cout << "  --arg:  ";
    for (const auto& a : p.extra_args) std::cout << " " << shell_quote(a);
    std::cout << "\n";
  }
  if (p.run_as) {
    std::cout << "  user:    " << p.run_as->name << " (uid " << p.run_as->uid << ", gid " << p.run_as->gid << " "
              << p.run_as->group << ", " << p.run_as->groups.size() << " groups)\n";
  }
  for (const auto& f : p.state) std::cout << "  state:   " << f.key << " = " << f.file << "  (" << f.origin << ")\n";
  std::cout << "  restart: " << ipt::launch::to_string(p.restart.policy) << ", max " << p.restart.max_restarts
            << ", delay " << p.restart.delay_s << " s; stop timeout " << p.stop_timeout_s << " s\n";
}

}  // namespace

int main(int argc, char** argv) {
  const ipt::config::Schema schema = launch_schema();
  ipt::cli::Program prog("ipt-launch", "Start and supervise the IPT components of one host from a launch manifest",
                         &schema);
  std::string manifest_path, host, until, only, exclude, user;
  std::vector<std::string> config_for, extra_args;
  bool dry_run = false;
  auto& app = prog.app();
  app.add_option("manifest", manifest_path, "Launch manifest (YAML), e.g. deploy/sim-local.yaml");
  app.add_option("--host", host, "Start the components of this host (default: config 'host', 'local')");
  app.add_option("--until", until, "Exit when this component ends for good, returning its exit code");
  app.add_option("--only", only, "Comma-separated component names to start (default all of the host)");
  app.add_option("--exclude", exclude, "Comma-separated component names not to start");
  app.add_option("--config-for", config_for, "NAME=FILE: use FILE as that component's config");
  app.add_option("--arg", extra_args, "NAME=ARG: append ARG to that component's arguments (repeatable)");
  app.add_option("--user", user,
                 "When started as root: run every component as this user (its groups + dialout), "
                 "like the units' User=ipt (default: the manifest's 'user', else the launcher's own)");
  app.add_flag("--dry-run", dry_run,
               "Print what each component will run (argv, environment, config file; overrides applied) and exit");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    if (manifest_path.empty()) {
      std::cerr << "ipt-launch: a manifest file is required (see --help)\n";
      return ipt::cli::kExitUsage;
    }
    const ipt::launch::Manifest manifest = ipt::launch::load_manifest_file(manifest_path);
    if (host.empty()) host = ctx.config.get_string("host");
    ipt::launch::SupervisorOptions opts;
    opts.bin_dir = ctx.config.get_string("bin_dir");
    if (opts.bin_dir.empty()) {
      std::error_code ec;
      opts.bin_dir = std::filesystem::read_symlink("/proc/self/exe", ec).parent_path().string();
    }
    // Only forward --domain when it was chosen explicitly (flag or IPT_DOMAIN_ID).
    if (app.count("--domain") > 0 || std::getenv("IPT_DOMAIN_ID") != nullptr) opts.domain_id = ctx.options.domain_id;
    if (app.count("--log-level") > 0) opts.log_level = ctx.options.log_level;
    if (app.count("--qos-set") > 0) opts.qos_set = ctx.options.qos_set;  // IPT_QOS_SET is inherited anyway
    if (!ctx.options.site_path.empty()) {
      // Already validated by the Program (78 on a bad one); the launcher needs its folders.
      const ipt::site::Site site = ipt::site::load_file(ctx.options.site_path);
      opts.site_file = std::filesystem::absolute(ctx.options.site_path).string();
      opts.cwd = site.state_dir;
      opts.chdir_children = true;
      opts.log_dir = site.log_dir;
    }
    opts.until = until;
    opts.user = user;
    if (std::error_code ec; std::filesystem::exists(manifest.dir + "/systemd/ipt.sysusers.conf", ec)) {
      opts.sysusers_file = manifest.dir + "/systemd/ipt.sysusers.conf";
    }
    for (const auto& cf : config_for) {
      auto [n, v] = name_value(cf, "--config-for");
      if (manifest.find(n) == nullptr) throw ipt::config::ConfigError("--config-for: no component '" + n + "' in " + manifest_path);
      opts.config_overrides[n] = std::filesystem::absolute(v).string();
    }
    for (const auto& a : extra_args) {
      auto [n, v] = name_value(a, "--arg");
      if (manifest.find(n) == nullptr) throw ipt::config::ConfigError("--arg: no component '" + n + "' in " + manifest_path);
      opts.extra_args[n].push_back(v);
    }
    const auto only_list = split(only, ',');
    const auto excl_list = split(exclude, ',');
    for (const auto& n : only_list) {
      if (manifest.find(n) == nullptr) throw ipt::config::ConfigError("--only: no component '" + n + "' in " + manifest_path);
    }
    std::vector<ipt::launch::ComponentSpec> selected;
    for (const auto& c : manifest.components) {
      if (c.host != host) continue;
      if (!only_list.empty() && std::find(only_list.begin(), only_list.end(), c.name) == only_list.end()) continue;
      if (std::find(excl_list.begin(), excl_list.end(), c.name) != excl_list.end()) continue;
      selected.push_back(c);
    }
    if (selected.empty()) {
      std::string hosts;
      for (const auto& h : manifest.hosts()) hosts += (hosts.empty() ? "" : ", ") + h;
      throw ipt::config::ConfigError("no component of " + manifest_path + " runs on host '" + host +
                                     "' (hosts in the manifest: " + hosts + ")");
    }
    if (!until.empty() && std::none_of(selected.begin(), selected.end(), [&](const auto& c) { return c.name == until; })) {
      throw ipt::config::ConfigError("--until " + until + ": not among the components started on host '" + host + "'");
    }
    ipt::launch::Supervisor sup(selected, opts);
    // The folders the children write their state into, before any child starts: a missing one is
    // created when the launcher can, anything else refuses to start with the command that fixes it.
    const ipt::launch::StateCheck state = sup.check_state(!dry_run);
    if (dry_run) {
      // The supervisor's own plans (the ones start() runs), not the manifest entries.
      for (const auto& p : sup.plans()) print_plan(p);
      if (!state.notes.empty() || !state.problems.empty()) std::cout << "state folders:\n";
      for (const auto& n : state.notes) std::cout << "  " << n << "\n";
      for (const auto& n : state.problems) std::cout << "  would refuse to start: " << n << "\n";
      return state.problems.empty() ? 0 : ipt::cli::kExitConfig;
    }
    for (const auto& n : state.notes) spdlog::info("state: {}", n);
    if (!state.problems.empty()) {
      for (const auto& n : state.problems) spdlog::critical("invalid config: state folder: {}", n);
      return ipt::cli::kExitConfig;
    }
    return sup.run();
  });
}
