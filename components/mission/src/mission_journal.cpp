#include "ipt/mission/mission_journal.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace ipt::mission {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const char* kind_name(CommandKind k) {
  switch (k) {
    case CommandKind::kRecharge: return "RECHARGE";
    case CommandKind::kAlign: return "ALIGN";
    case CommandKind::kCharge: return "CHARGE";
    case CommandKind::kCharacterize: return "CHARACTERIZE";
    case CommandKind::kAbort: return "ABORT";
    case CommandKind::kUnknown: return "UNKNOWN";
  }
  return "UNKNOWN";
}

CommandKind kind_from(const std::string& n) {
  for (CommandKind k : {CommandKind::kRecharge, CommandKind::kAlign, CommandKind::kCharge, CommandKind::kCharacterize,
                        CommandKind::kAbort}) {
    if (n == kind_name(k)) return k;
  }
  throw std::runtime_error("unknown command kind '" + n + "'");
}

Phase phase_from(const std::string& n) {
  for (Phase p : {Phase::kIdle, Phase::kAligning, Phase::kCharging, Phase::kCollecting, Phase::kCharacterizing,
                  Phase::kDone, Phase::kFailed, Phase::kAborted}) {
    if (n == to_string(p)) return p;
  }
  throw std::runtime_error("unknown phase '" + n + "'");
}

void write_all(int fd, const std::string& text, const std::string& path) {
  std::size_t off = 0;
  while (off < text.size()) {
    const ssize_t n = ::write(fd, text.data() + off, text.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw std::runtime_error("mission journal " + path + ": write: " + std::strerror(errno));
    off += static_cast<std::size_t>(n);
  }
}

}  // namespace

MissionJournal::MissionJournal(std::string path, std::string vehicle_id)
    : path_(std::move(path)), vehicle_id_(std::move(vehicle_id)) {}

void MissionJournal::save(const Snapshot& s) const {
  if (path_.empty()) return;
  const Status& st = s.status;
  const json j{{"version", 1},
               {"vehicle_id", vehicle_id_},
               {"kind", kind_name(s.kind)},
               {"distal_min_m", s.distal_min_m},
               {"distal_max_m", s.distal_max_m},
               {"chunks_seen", s.chunks_seen},
               {"mission_id", st.mission_id},
               {"command_id", st.command_id},
               {"node_id", st.node_id},
               {"phase", to_string(st.phase)},
               {"moves", st.moves},
               {"readings", st.readings},
               {"estimate_x_m", st.estimate.x_m},
               {"estimate_y_m", st.estimate.y_m},
               {"estimate_h_m", st.estimate_h_m},
               {"estimate_spread_m", st.estimate_spread_m},
               {"energy_delivered_j", st.energy_delivered_j},
               {"target_energy_j", st.target_energy_j},
               {"records_collected", st.records_collected},
               {"started_ns", st.started_ns},
               {"ended_ns", st.ended_ns},
               {"duration_s", st.duration_s},
               {"path_m", st.path_m},
               {"result", st.result},
               {"error_text", st.error_text}};
  const std::string tmp = path_ + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
  if (fd < 0) throw std::runtime_error("mission journal " + tmp + ": open: " + std::strerror(errno));
  try {
    write_all(fd, j.dump() + "\n", tmp);
    if (::fsync(fd) != 0) throw std::runtime_error("mission journal " + tmp + ": fsync: " + std::strerror(errno));
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  if (std::rename(tmp.c_str(), path_.c_str()) != 0) {
    throw std::runtime_error("mission journal " + path_ + ": rename: " + std::strerror(errno));
  }
  // The rename itself must reach the disk: fsync the folder.
  const std::string dir = fs::path(path_).has_parent_path() ? fs::path(path_).parent_path().string() : ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

std::optional<Snapshot> MissionJournal::load() const {
  if (path_.empty()) return std::nullopt;
  std::ifstream in(path_);
  if (!in) return std::nullopt;
  std::stringstream text;
  text << in.rdbuf();
  try {
    const json j = json::parse(text.str());
    if (j.at("version").get<int>() != 1) throw std::runtime_error("unknown version " + j.at("version").dump());
    const std::string v = j.at("vehicle_id").get<std::string>();
    if (v != vehicle_id_) throw std::runtime_error("it is vehicle '" + v + "''s, this is '" + vehicle_id_ + "'");
    Snapshot s;
    s.kind = kind_from(j.at("kind").get<std::string>());
    s.distal_min_m = j.at("distal_min_m").get<double>();
    s.distal_max_m = j.at("distal_max_m").get<double>();
    s.chunks_seen = j.at("chunks_seen").get<std::vector<std::uint32_t>>();
    Status& st = s.status;
    st.mission_id = j.at("mission_id").get<std::uint64_t>();
    st.command_id = j.at("command_id").get<std::uint64_t>();
    st.node_id = j.at("node_id").get<std::string>();
    st.phase = phase_from(j.at("phase").get<std::string>());
    st.moves = j.at("moves").get<std::uint32_t>();
    st.readings = j.at("readings").get<std::uint32_t>();
    st.estimate.x_m = j.at("estimate_x_m").get<double>();
    st.estimate.y_m = j.at("estimate_y_m").get<double>();
    st.estimate_h_m = j.at("estimate_h_m").get<double>();
    st.estimate_spread_m = j.at("estimate_spread_m").get<double>();
    st.energy_delivered_j = j.at("energy_delivered_j").get<double>();
    st.target_energy_j = j.at("target_energy_j").get<double>();
    st.records_collected = j.at("records_collected").get<std::uint32_t>();
    st.started_ns = j.at("started_ns").get<std::int64_t>();
    st.ended_ns = j.at("ended_ns").get<std::int64_t>();
    st.duration_s = j.at("duration_s").get<double>();
    st.path_m = j.at("path_m").get<double>();
    st.result = j.at("result").get<std::string>();
    st.error_text = j.at("error_text").get<std::string>();
    return s;
  } catch (const std::exception& e) {
    const std::string bad = path_ + ".bad";
    spdlog::error("mission journal {}: not resumed ({}); kept as {}", path_, e.what(), bad);
    std::rename(path_.c_str(), bad.c_str());
    return std::nullopt;
  }
}

}  // namespace ipt::mission
