#include "ipt/launch/state_dirs.hpp"

#include <grp.h>
#include <pwd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <algorithm>
#include <cstdio>
#include <map>

namespace ipt::launch {

namespace fs = std::filesystem;

namespace {

RunAs from_passwd(const passwd& pw) {
  RunAs u;
  u.name = pw.pw_name;
  u.uid = pw.pw_uid;
  u.gid = pw.pw_gid;
  u.home = pw.pw_dir ? pw.pw_dir : "/";
  if (const group* g = getgrgid(pw.pw_gid)) u.group = g->gr_name;
  else u.group = std::to_string(pw.pw_gid);
  int n = 64;
  std::vector<gid_t> groups(static_cast<std::size_t>(n));
  if (getgrouplist(pw.pw_name, pw.pw_gid, groups.data(), &n) < 0) {
    groups.resize(static_cast<std::size_t>(n));
    getgrouplist(pw.pw_name, pw.pw_gid, groups.data(), &n);
  }
  groups.resize(static_cast<std::size_t>(std::max(n, 0)));
  // The units give ipt-actuator and ipt-bridge the serial ttys with SupplementaryGroups=dialout.
  if (const group* d = getgrnam("dialout")) {
    if (std::find(groups.begin(), groups.end(), d->gr_gid) == groups.end()) groups.push_back(d->gr_gid);
  }
  u.groups = std::move(groups);
  return u;
}

// errno-style result of access(path, mode) done as `who` (in a child that takes its ids when
// that is not the launcher's own user), 0 when allowed.
int access_as(const RunAs& who, const std::string& path, int mode) {
  if (who.uid == getuid()) return access(path.c_str(), mode) == 0 ? 0 : errno;
  const pid_t pid = fork();
  if (pid < 0) return errno;
  if (pid == 0) {
    if (setgroups(who.groups.size(), who.groups.data()) != 0 || setgid(who.gid) != 0 || setuid(who.uid) != 0) _exit(EPERM);
    _exit(access(path.c_str(), mode) == 0 ? 0 : (errno & 0xff));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : EIO;
}

std::string describe(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return "missing";
  const passwd* pw = getpwuid(st.st_uid);
  const group* gr = getgrgid(st.st_gid);
  char mode[8];
  std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
  return std::string("owner ") + (pw ? pw->pw_name : std::to_string(st.st_uid)) + ":" +
         (gr ? gr->gr_name : std::to_string(st.st_gid)) + ", mode " + mode;
}

void collect(const YAML::Node& node, const std::string& prefix, std::map<std::string, std::string>& out) {
  if (!node.IsMap()) return;
  for (const auto& kv : node) {
    const std::string key = prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>();
    if (kv.second.IsMap()) collect(kv.second, key, out);  // a section given twice is walked twice
    else if (kv.second.IsScalar()) out[key] = kv.second.as<std::string>();
  }
}

}  // namespace

std::optional<RunAs> lookup_user(const std::string& name) {
  const passwd* pw = getpwnam(name.c_str());
  if (pw == nullptr) return std::nullopt;
  return from_passwd(*pw);
}

RunAs current_user() {
  if (const passwd* pw = getpwuid(getuid())) return from_passwd(*pw);
  RunAs u;
  u.name = std::to_string(getuid());
  u.uid = getuid();
  u.gid = getgid();
  u.group = std::to_string(getgid());
  return u;
}

const std::vector<std::string>& state_file_keys() {
  static const std::vector<std::string> keys{"store.path",    "archive.path",          "history.path",
                                             "http.port_file", "transport.serial_link", "fleet.truth_path",
                                             "state.path"};
  return keys;
}

std::vector<StateFile> state_files(const std::string& component, const std::string& config_file,
                                   const std::vector<std::string>& argv, const std::string& cwd) {
  std::map<std::string, std::string> values, origin;
  if (!config_file.empty()) {
    try {
      std::map<std::string, std::string> all;
      collect(YAML::LoadFile(config_file), "", all);
      for (const auto& k : state_file_keys()) {
        if (auto it = all.find(k); it != all.end()) {
          values[k] = it->second;
          origin[k] = config_file;
        }
      }
    } catch (const std::exception&) {
      // Unreadable or not YAML: the component refuses its config itself (78), naming the error.
    }
  }
  for (std::size_t i = 0; i < argv.size(); ++i) {
    std::string kv;
    if (argv[i] == "--set" && i + 1 < argv.size()) kv = argv[++i];
    else if (argv[i].rfind("--set=", 0) == 0) kv = argv[i].substr(6);
    else continue;
    const auto eq = kv.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = kv.substr(0, eq);
    if (std::find(state_file_keys().begin(), state_file_keys().end(), k) == state_file_keys().end()) continue;
    values[k] = kv.substr(eq + 1);
    origin[k] = "--set";
  }
  std::vector<StateFile> out;
  for (const auto& k : state_file_keys()) {
    auto it = values.find(k);
    if (it == values.end() || it->second.empty()) continue;
    fs::path p(it->second);
    if (p.is_relative()) p = fs::path(cwd) / p;
    out.push_back({component, k, p.lexically_normal().string(), origin[k]});
  }
  return out;
}

StateCheck check_state_dirs(const std::vector<StateFile>& files, const RunAs& writer,
                            const std::optional<RunAs>& owner, bool create) {
  StateCheck r;
  const bool root = geteuid() == 0;
  const RunAs self = current_user();
  for (const StateFile& f : files) {
    const std::string dir = fs::path(f.file).parent_path().string();
    const std::string what = f.component + ": " + f.key + " = " + f.file + " (" + f.origin + ")";
    const std::string install = "install -d -m 0750 -o " + writer.name + " -g " + writer.group + " " + dir;
    const std::string sudo = root ? "" : "sudo ";
    std::error_code ec;
    if (!fs::exists(dir, ec)) {
      // The folders to make, outermost first, below the nearest existing one.
      std::vector<fs::path> missing;
      fs::path p = dir;
      while (!p.empty() && !fs::exists(p, ec) && p != p.parent_path()) {
        missing.insert(missing.begin(), p);
        p = p.parent_path();
      }
      if (int e = access_as(self, p.string(), W_OK | X_OK); e != 0) {
        r.problems.push_back(what + ": folder " + dir + " does not exist and ipt-launch (user " + self.name +
                             ") cannot create it in " + p.string() + " (" + std::strerror(e) + ", " +
                             describe(p.string()) + "); create it with: " + sudo + install);
        continue;
      }
      const std::string owned = root && owner ? owner->name + ":" + owner->group : self.name;
      if (!create) {
        r.notes.push_back(what + ": folder " + dir + " is missing: will be created (mode 0750, owner " + owned + ")");
        continue;
      }
      bool made = true;
      for (const fs::path& m : missing) {
        if (mkdir(m.c_str(), 0750) != 0 && errno != EEXIST) {
          r.problems.push_back(what + ": cannot create folder " + m.string() + " (" + std::strerror(errno) +
                               "); create it with: " + sudo + install);
          made = false;
          break;
        }
        chmod(m.c_str(), 0750);  // whatever the umask
        if (root && owner && chown(m.c_str(), owner->uid, owner->gid) != 0) {
          r.problems.push_back(what + ": cannot give folder " + m.string() + " to " + owner->name + " (" +
                               std::strerror(errno) + "); run: chown " + owner->name + ":" + owner->group + " " +
                               m.string());
          made = false;
          break;
        }
      }
      if (!made) continue;
      r.notes.push_back(what + ": created folder " + dir + " (" + describe(dir) + ")");
    } else if (!fs::is_directory(dir, ec)) {
      r.problems.push_back(what + ": " + dir + " is not a folder; choose another " + f.key);
      continue;
    }
    // The writer must reach the folder (search permission on every parent) and write in it.
    if (int e = access_as(writer, dir, X_OK); e != 0) {
      std::string blocker = dir;
      for (fs::path p = fs::path(dir).parent_path(); !p.empty(); p = p.parent_path()) {
        if (access_as(writer, p.string(), X_OK) != 0) blocker = p.string();
        if (p == p.parent_path()) break;
      }
      r.problems.push_back(what + ": user " + writer.name + " cannot enter " + blocker + " (" + std::strerror(e) +
                           ", " + describe(blocker) + "); choose a folder it can reach, or run: " + sudo +
                           "chmod o+x " + blocker);
      continue;
    }
    if (int e = access_as(writer, dir, W_OK | X_OK); e != 0) {
      r.problems.push_back(what + ": user " + writer.name + " cannot write in folder " + dir + " (" + std::strerror(e) +
                           ", " + describe(dir) + "); run: " + sudo + "chown " + writer.name + ":" + writer.group +
                           " " + dir + " && " + sudo + "chmod 0750 " + dir);
      continue;
    }
    // The file and SQLite's companions (left owned by root by an earlier run as root, say).
    bool file_ok = true;
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
      const std::string file = f.file + suffix;
      if (!fs::exists(file, ec)) continue;
      if (int e = access_as(writer, file, R_OK | W_OK); e != 0) {
        r.problems.push_back(what + ": user " + writer.name + " cannot write " + file + " (" + std::strerror(e) +
                             ", " + describe(file) + "); run: " + sudo + "chown " + writer.name + ":" +
                             writer.group + " " + file);
        file_ok = false;
        break;
      }
    }
    if (!file_ok) continue;
    r.notes.push_back(what + ": folder " + dir + " writable by " + writer.name + " (" + describe(dir) + ")");
  }
  return r;
}

}  // namespace ipt::launch
