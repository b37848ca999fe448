#include "ipt/launch/supervisor.hpp"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstddef>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <thread>

#include "ipt/common/config.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"

namespace ipt::launch {

namespace fs = std::filesystem;

namespace {
constexpr int kExitUsage = 64;
constexpr int kExitConfig = 78;
constexpr int kExitNotFound = 127;

void set_nonblocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }
}  // namespace

struct Supervisor::Child {
  ComponentSpec spec;            // overrides applied
  std::string manifest_config;   // spec.config before --config-for
  std::optional<RunAs> run_as;
  pid_t pid{-1};
  int fd[2]{-1, -1};        // read ends of the child's stdout, stderr
  std::string partial[2];   // bytes after the last newline
  int restarts{0};
  bool final{false};        // ended and will not be restarted
  int exit_code{0};         // 128 + signal when killed
  double restart_at_s{-1};  // monotonic time of a pending restart
  FILE* log{nullptr};       // <log_dir>/<name>.log, opened at the first start
  double started_s{-1};     // monotonic time of the current start
  double kicked_s{-1};      // last WATCHDOG=1 / READY=1
  bool armed{false};        // the first notification arrived: the watchdog runs from then on
};

Supervisor::Supervisor(std::vector<ComponentSpec> components, SupervisorOptions options)
    : options_(std::move(options)) {
  for (auto& c : components) {
    Child ch;
    ch.spec = std::move(c);
    ch.manifest_config = ch.spec.config;
    if (auto it = options_.config_overrides.find(ch.spec.name); it != options_.config_overrides.end()) {
      ch.spec.config = it->second;
    }
    ch.run_as = resolve_user(ch.spec);
    children_.push_back(std::move(ch));
  }
  if (options_.cwd.empty()) {
    std::error_code ec;
    options_.cwd = fs::current_path(ec).string();
  }
  open_notify_socket();  // before plans(): the children's NOTIFY_SOCKET names it
}

std::optional<RunAs> Supervisor::resolve_user(const ComponentSpec& c) const {
  const bool from_option = !options_.user.empty();
  const std::string name = from_option ? options_.user : c.user;
  if (name.empty()) return std::nullopt;
  const RunAs self = current_user();
  if (name == self.name) return std::nullopt;
  const std::string origin = from_option ? "--user " + name : c.name + ": user: " + name;
  if (geteuid() != 0) {
    if (from_option) {
      throw config::ConfigError(origin + ": ipt-launch runs as " + self.name + " (uid " + std::to_string(getuid()) +
                                "); only root can start the components as another user");
    }
    spdlog::warn("{}: not root, so {} runs as {}", origin, c.name, self.name);
    return std::nullopt;
  }
  std::optional<RunAs> u = lookup_user(name);
  if (!u) {
    const std::string sysusers = options_.sysusers_file.empty() || name != "ipt"
                                     ? ""
                                     : "systemd-sysusers " + options_.sysusers_file + "  (or: ";
    throw config::ConfigError(origin + ": no such user; create it with: " + sysusers +
                              "useradd --system --user-group --home-dir /var/lib/ipt --shell /usr/sbin/nologin " +
                              name + (sysusers.empty() ? "" : ")"));
  }
  if (u->uid == 0) return std::nullopt;
  return u;
}

Supervisor::~Supervisor() {
  if (notify_fd_ >= 0) close(notify_fd_);
  for (auto& c : children_) {
    if (c.log) std::fclose(c.log);
    c.log = nullptr;
    for (int& f : c.fd) {
      if (f >= 0) close(f);
      f = -1;
    }
  }
}

std::vector<std::string> Supervisor::command_line(const ComponentSpec& c) const {
  std::vector<std::string> argv;
  std::string exe = c.executable;
  if (exe.find('/') == std::string::npos && !options_.bin_dir.empty()) {
    std::error_code ec;
    const fs::path cand = fs::path(options_.bin_dir) / exe;
    if (fs::exists(cand, ec)) exe = cand.string();
  }
  argv.push_back(exe);
  if (!c.config.empty()) argv.insert(argv.end(), {"--config", c.config});
  if (!c.profiles.empty()) argv.insert(argv.end(), {"--profiles", c.profiles});
  if (options_.domain_id >= 0) argv.insert(argv.end(), {"--domain", std::to_string(options_.domain_id)});
  if (!options_.log_level.empty()) argv.insert(argv.end(), {"--log-level", options_.log_level});
  argv.insert(argv.end(), c.args.begin(), c.args.end());
  if (auto it = options_.extra_args.find(c.name); it != options_.extra_args.end()) {
    argv.insert(argv.end(), it->second.begin(), it->second.end());
  }
  return argv;
}

ChildPlan Supervisor::plan(const Child& c) const {
  ChildPlan p;
  p.name = c.spec.name;
  p.host = c.spec.host;
  p.argv = command_line(c.spec);
  p.config = c.spec.config;
  p.manifest_config = c.manifest_config;
  if (auto it = options_.extra_args.find(c.spec.name); it != options_.extra_args.end()) p.extra_args = it->second;
  p.restart = c.spec.restart;
  p.stop_timeout_s = c.spec.stop_timeout_s;
  p.run_as = c.run_as;
  p.state = state_files(c.spec.name, p.config, p.argv, options_.cwd);
  if (options_.chdir_children) p.cwd = options_.cwd;
  if (!options_.log_dir.empty()) p.log_file = (fs::path(options_.log_dir) / (c.spec.name + ".log")).string();
  auto set = [&p](const std::string& k, const std::string& v, const char* origin) {
    for (std::size_t i = 0; i < p.env.size(); ++i) {
      if (p.env[i].first == k) {
        p.env[i].second = v;
        p.env_origin[i] = origin;
        return;
      }
    }
    p.env.emplace_back(k, v);
    p.env_origin.emplace_back(origin);
  };
  if (c.run_as) {  // as systemd's User= does; the manifest's env may still override them
    set("HOME", c.run_as->home, "user");
    set("USER", c.run_as->name, "user");
    set("LOGNAME", c.run_as->name, "user");
  }
  for (const auto& [k, v] : c.spec.env) set(k, v, "manifest");
  if (options_.domain_id >= 0) set("IPT_DOMAIN_ID", std::to_string(options_.domain_id), "--domain");
  // The environment, not an argument: every ipt executable reads IPT_QOS_SET, and a child that
  // is not one (a shell, a broker) is not handed an option it does not know.
  if (!options_.qos_set.empty()) set("IPT_QOS_SET", options_.qos_set, "--qos-set");
  if (!options_.site_file.empty()) set("IPT_SITE_FILE", options_.site_file, "--site");
  if (c.spec.watchdog_s > 0) {
    // What systemd gives a unit with WatchdogSec=: the components' ipt::service::Watchdog pings
    // at half this period.
    set("NOTIFY_SOCKET", notify_name_, "watchdog_s");
    set("WATCHDOG_USEC", std::to_string(static_cast<long long>(c.spec.watchdog_s * 1e6)), "watchdog_s");
  }
  return p;
}

std::vector<ChildPlan> Supervisor::plans() const {
  std::vector<ChildPlan> out;
  for (const auto& c : children_) out.push_back(plan(c));
  return out;
}

StateCheck Supervisor::check_state(bool create) const {
  StateCheck all;
  const RunAs self = current_user();
  // Folders made as root belong to the children's user, else to ipt when it exists (as
  // deploy/systemd/ipt.tmpfiles.conf makes them), so that the systemd units can use them later.
  const std::optional<RunAs> ipt = geteuid() == 0 ? lookup_user("ipt") : std::nullopt;
  for (const auto& c : children_) {
    const ChildPlan p = plan(c);
    const RunAs& writer = p.run_as ? *p.run_as : self;
    const std::optional<RunAs> owner = geteuid() != 0 ? std::nullopt : p.run_as ? p.run_as : ipt;
    auto add = [&all](const StateCheck& one) {
      all.notes.insert(all.notes.end(), one.notes.begin(), one.notes.end());
      all.problems.insert(all.problems.end(), one.problems.begin(), one.problems.end());
    };
    add(check_state_dirs(p.state, writer, owner, create));
    // The site's folders: the state folder the child starts in (written by the child) and its log
    // file (written by the launcher itself).
    if (!p.cwd.empty()) {
      add(check_state_dirs({{c.spec.name, "IPT_STATE_DIR", (fs::path(p.cwd) / ".").string(), options_.site_file}},
                           writer, owner, create));
    }
    if (!p.log_file.empty()) {
      add(check_state_dirs({{c.spec.name, "IPT_LOG_DIR", p.log_file, options_.site_file}}, self,
                           geteuid() == 0 ? ipt : std::nullopt, create));
    }
  }
  return all;
}

void Supervisor::start(Child& c) {
  const ChildPlan p = plan(c);
  const std::vector<std::string>& argv_s = p.argv;
  int out[2], err[2];
  if (pipe(out) != 0 || pipe(err) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    setpgid(0, 0);
    if (p.run_as) {
      // Groups first, then gid, then uid (after setuid nothing else could be changed).
      if (setgroups(p.run_as->groups.size(), p.run_as->groups.data()) != 0 || setgid(p.run_as->gid) != 0 ||
          setuid(p.run_as->uid) != 0) {
        const std::string msg = "cannot switch to user '" + p.run_as->name + "': " + std::strerror(errno) + "\n";
        (void)!write(err[1], msg.data(), msg.size());
        _exit(kExitConfig);
      }
    }
    // After the uid change, which clears the parent-death signal.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(1);  // launcher died between fork and prctl
    if (!p.cwd.empty() && chdir(p.cwd.c_str()) != 0) {
      const std::string msg = "cannot enter the state folder " + p.cwd + ": " + std::strerror(errno) + "\n";
      (void)!write(err[1], msg.data(), msg.size());
      _exit(kExitConfig);
    }
    dup2(out[1], STDOUT_FILENO);
    dup2(err[1], STDERR_FILENO);
    close(out[0]); close(out[1]); close(err[0]); close(err[1]);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGPIPE, SIG_DFL);
    // The launcher is single-threaded, so setenv after fork is safe here. A notify socket of our
    // own supervisor (systemd's, when the launcher is a unit) is never the child's.
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("WATCHDOG_PID");
    for (const auto& [k, v] : p.env) setenv(k.c_str(), v.c_str(), 1);
    std::vector<char*> argv;
    for (const auto& a : argv_s) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    const std::string msg = "cannot execute '" + argv_s[0] + "': " + std::strerror(errno) + "\n";
    (void)!write(STDERR_FILENO, msg.data(), msg.size());
    _exit(kExitNotFound);
  }
  setpgid(pid, pid);  // also from the parent, so the group exists before we ever signal it
  close(out[1]);
  close(err[1]);
  for (int& f : c.fd) {
    if (f >= 0) close(f);
  }
  c.fd[0] = out[0];
  c.fd[1] = err[0];
  set_nonblocking(c.fd[0]);
  set_nonblocking(c.fd[1]);
  c.pid = pid;
  c.restart_at_s = -1;
  c.started_s = c.kicked_s = ipt::time::monotonic_s();
  c.armed = false;
  if (!p.log_file.empty() && c.log == nullptr) {
    c.log = std::fopen(p.log_file.c_str(), "ae");
    if (c.log == nullptr) spdlog::error("{}: cannot append to {}: {}", c.spec.name, p.log_file, std::strerror(errno));
  }
  std::string line;
  for (const auto& a : argv_s) line += (line.empty() ? "" : " ") + a;
  spdlog::info("started {} (pid {}{}): {}", c.spec.name, pid, p.run_as ? ", user " + p.run_as->name : "", line);
}

void Supervisor::emit(Child& c, int stream, bool flush_partial) {
  std::string& buf = c.partial[stream];
  FILE* out = stream == 0 ? stdout : stderr;
  std::size_t start = 0;
  for (std::size_t nl; (nl = buf.find('\n', start)) != std::string::npos; start = nl + 1) {
    std::fprintf(out, "[%s] %.*s\n", c.spec.name.c_str(), static_cast<int>(nl - start), buf.data() + start);
    if (c.log) std::fprintf(c.log, "%.*s\n", static_cast<int>(nl - start), buf.data() + start);
  }
  buf.erase(0, start);
  if (flush_partial && !buf.empty()) {
    std::fprintf(out, "[%s] %s\n", c.spec.name.c_str(), buf.c_str());
    if (c.log) std::fprintf(c.log, "%s\n", buf.c_str());
    buf.clear();
  }
  std::fflush(out);
  if (c.log) std::fflush(c.log);
}

void Supervisor::pump(int timeout_ms) {
  std::vector<pollfd> fds;
  std::vector<std::pair<Child*, int>> owners;
  for (auto& c : children_) {
    for (int s = 0; s < 2; ++s) {
      if (c.fd[s] >= 0) {
        fds.push_back({c.fd[s], POLLIN, 0});
        owners.emplace_back(&c, s);
      }
    }
  }
  if (notify_fd_ >= 0) {
    fds.push_back({notify_fd_, POLLIN, 0});
    owners.emplace_back(nullptr, -1);
  }
  if (fds.empty()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
    return;
  }
  if (poll(fds.data(), fds.size(), timeout_ms) <= 0) return;
  char buf[8192];
  for (std::size_t i = 0; i < fds.size(); ++i) {
    if ((fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
    auto [c, s] = owners[i];
    if (c == nullptr) {
      read_notifications();
      continue;
    }
    const ssize_t n = read(fds[i].fd, buf, sizeof buf);
    if (n > 0) {
      c->partial[s].append(buf, static_cast<std::size_t>(n));
      emit(*c, s, false);
    } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
      emit(*c, s, true);
      close(c->fd[s]);
      c->fd[s] = -1;
    }
  }
}

void Supervisor::reap() {
  for (;;) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid <= 0) return;
    for (auto& c : children_) {
      if (c.pid != pid) continue;
      c.pid = -1;
      const bool signalled = WIFSIGNALED(status);
      c.exit_code = signalled ? 128 + WTERMSIG(status) : WEXITSTATUS(status);
      const bool failed = c.exit_code != 0;
      const bool fixable = c.exit_code != kExitUsage && c.exit_code != kExitConfig &&
                           c.exit_code != kExitNotFound;
      if (signalled) {
        spdlog::warn("{} killed by signal {}", c.spec.name, WTERMSIG(status));
      } else if (failed) {
        spdlog::warn("{} exited with code {}{}", c.spec.name, c.exit_code,
                     c.exit_code == kExitConfig ? " (invalid config: not restarted)" : "");
      } else {
        spdlog::info("{} exited with code 0", c.spec.name);
      }
      const double now = ipt::time::monotonic_s();
      const double ran_s = c.started_s >= 0 ? now - c.started_s : 0.0;
      if (failed && c.restarts > 0 && ran_s >= c.spec.restart.stable_s) {
        // It ran well this time: a crash days later must not find the budget spent long ago.
        spdlog::info("{} ran {:.0f} s (>= stable_s {:.0f} s) before failing: restart budget and delay reset",
                     c.spec.name, ran_s, c.spec.restart.stable_s);
        c.restarts = 0;
      }
      if (failed && fixable && !ipt::shutdown::requested() &&
          c.spec.restart.policy == RestartPolicy::kOnFailure && c.restarts < c.spec.restart.max_restarts) {
        // Exponential backoff over failures in a row: delay_s, 2 x, 4 x, ... up to max_delay_s.
        const double delay = std::min(c.spec.restart.max_delay_s, c.spec.restart.delay_s * std::pow(2.0, c.restarts));
        ++c.restarts;
        c.restart_at_s = now + delay;
        spdlog::warn("restarting {} in {:.1f} s (restart {}/{})", c.spec.name, delay, c.restarts,
                     c.spec.restart.max_restarts);
      } else {
        c.final = true;
      }
    }
  }
}

void Supervisor::stop_all() {
  double grace_s = 0.1;
  for (auto& c : children_) {
    c.restart_at_s = -1;
    if (c.pid > 0) {
      kill(-c.pid, SIGTERM);
      grace_s = std::max(grace_s, c.spec.stop_timeout_s);
    }
  }
  const double deadline = ipt::time::monotonic_s() + grace_s;
  auto any_running = [&] {
    for (auto& c : children_) {
      if (c.pid > 0) return true;
    }
    return false;
  };
  while (any_running() && ipt::time::monotonic_s() < deadline) {
    pump(50);
    reap();
  }
  for (auto& c : children_) {
    if (c.pid > 0) {
      spdlog::warn("{} did not stop within {:.1f} s: SIGKILL", c.spec.name, grace_s);
      kill(-c.pid, SIGKILL);
    }
  }
  const double hard_deadline = ipt::time::monotonic_s() + 5.0;
  while (any_running() && ipt::time::monotonic_s() < hard_deadline) {
    pump(50);
    reap();
  }
  // Descendants that left the child's group keep the pipe open; do not wait for them.
  for (auto& c : children_) {
    for (int s = 0; s < 2; ++s) {
      if (c.fd[s] >= 0) {
        emit(c, s, true);
        close(c.fd[s]);
        c.fd[s] = -1;
      }
    }
    c.final = true;
  }
}

void Supervisor::open_notify_socket() {
  if (notify_fd_ >= 0) return;
  if (std::none_of(children_.begin(), children_.end(), [](const Child& c) { return c.spec.watchdog_s > 0; })) return;
  notify_fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (notify_fd_ < 0) throw std::runtime_error(std::string("notify socket: ") + std::strerror(errno));
  // Abstract name (no file to clean up); the sender's pid comes with every datagram (SO_PASSCRED),
  // so only a child's own notifications count for it.
  const std::string name = "ipt-launch-" + std::to_string(getpid()) + "-" +
                           std::to_string(static_cast<long long>(ipt::time::monotonic_s() * 1e6));
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path + 1, name.data(), std::min(name.size(), sizeof addr.sun_path - 2));
  const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size());
  const int on = 1;
  if (bind(notify_fd_, reinterpret_cast<sockaddr*>(&addr), len) != 0 ||
      setsockopt(notify_fd_, SOL_SOCKET, SO_PASSCRED, &on, sizeof on) != 0) {
    throw std::runtime_error(std::string("notify socket: ") + std::strerror(errno));
  }
  notify_name_ = "@" + name;
}

void Supervisor::read_notifications() {
  for (;;) {
    char buf[4096];
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(ucred))];
    iovec iov{buf, sizeof buf - 1};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = recvmsg(notify_fd_, &msg, MSG_DONTWAIT);
    if (n < 0) return;
    pid_t sender = -1;
    for (cmsghdr* cm = CMSG_FIRSTHDR(&msg); cm != nullptr; cm = CMSG_NXTHDR(&msg, cm)) {
      if (cm->cmsg_level == SOL_SOCKET && cm->cmsg_type == SCM_CREDENTIALS) {
        ucred cred{};
        std::memcpy(&cred, CMSG_DATA(cm), sizeof cred);
        sender = cred.pid;
      }
    }
    const std::string text(buf, static_cast<std::size_t>(n));
    for (auto& c : children_) {
      if (c.pid <= 0 || c.pid != sender) continue;
      if (text.find("WATCHDOG=1") != std::string::npos || text.find("READY=1") != std::string::npos) {
        if (!c.armed) spdlog::info("{}: watchdog armed ({:.1f} s)", c.spec.name, c.spec.watchdog_s);
        c.kicked_s = ipt::time::monotonic_s();
        c.armed = true;
      }
    }
  }
}

int Supervisor::run() {
  ipt::shutdown::install_handlers();
  signal(SIGPIPE, SIG_IGN);
  for (auto& c : children_) start(c);
  for (;;) {
    pump(100);
    reap();
    if (ipt::shutdown::requested()) {
      spdlog::info("stop requested: stopping {} component(s)", children_.size());
      stop_all();
      return options_.until.empty() ? 0 : 130;
    }
    const double now = ipt::time::monotonic_s();
    bool all_final = true;
    for (auto& c : children_) {
      if (c.pid > 0 && c.armed && c.spec.watchdog_s > 0 && now - c.kicked_s > c.spec.watchdog_s) {
        // As systemd does when WatchdogSec= passes without WATCHDOG=1, except that SIGKILL also
        // ends a stopped (SIGSTOP) process, which a SIGABRT would not until it is continued.
        spdlog::error("{} (pid {}): no WATCHDOG=1 for {:.1f} s (watchdog_s {:.1f}): frozen or hung, killing it",
                      c.spec.name, c.pid, now - c.kicked_s, c.spec.watchdog_s);
        kill(-c.pid, SIGKILL);
        kill(c.pid, SIGKILL);
        c.armed = false;  // once
      }
      if (c.restart_at_s >= 0 && now >= c.restart_at_s) start(c);
      if (!c.final) all_final = false;
      if (!options_.until.empty() && c.spec.name == options_.until && c.final) {
        spdlog::info("{} ended (code {}): stopping the others", c.spec.name, c.exit_code);
        stop_all();
        return c.exit_code;
      }
    }
    if (all_final) {
      for (auto& c : children_) {
        if (c.exit_code != 0) return c.exit_code;
      }
      return 0;
    }
  }
}

}  // namespace ipt::launch
