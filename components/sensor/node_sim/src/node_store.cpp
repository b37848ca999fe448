#include "ipt/node_sim/node_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ipt::node_sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

void fsync_path(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

NodeStore NodeStore::open(const std::string& path, std::uint32_t node_id, const SeedParams& seed,
                          std::uint32_t now_unix_s, std::mt19937_64& rng) {
  NodeStore s;
  s.path_ = path;
  s.node_id_ = node_id;
  std::ifstream in(path);
  if (!in) {
    s.soc_ = seed.initial_soc;
    const auto n = static_cast<std::uint32_t>(std::floor(seed.history_days * 86400.0 / seed.interval_s));
    for (std::uint32_t i = 0; i < n; ++i) {
      const double t = now_unix_s - (n - i) * seed.interval_s;
      s.take_reading(static_cast<std::uint32_t>(t), rng);
    }
    s.save();
    return s;
  }
  std::string line;
  int line_no = 0;
  auto bad = [&](const std::string& why) {
    return std::runtime_error("node store " + path + " line " + std::to_string(line_no) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (line_no == 1) {
      int version = 0;
      ls >> version;
      if (key != "ipt-node-store" || version != 1) throw bad("not an ipt-node-store version 1 file");
      continue;
    }
    if (key == "R") {
      radio::StoredReading r;
      unsigned vwc = 0, temp = 0, cond = 0;
      ls >> r.record_id >> r.taken_time_s >> vwc >> temp >> cond;
      if (!ls || vwc > radio::kMaxCode12 || temp > radio::kMaxCode12 || cond > radio::kMaxCode12) {
        throw bad("malformed reading");
      }
      r.codes = {static_cast<std::uint16_t>(vwc), static_cast<std::uint16_t>(temp),
                 static_cast<std::uint16_t>(cond)};
      s.records_[r.record_id] = r;
    } else if (key == "node_id") {
      std::uint32_t id = 0;
      ls >> id;
      if (id != node_id) throw bad("belongs to node " + std::to_string(id) + ", not " + std::to_string(node_id));
    } else if (key == "next_record_id") {
      ls >> s.next_record_id_;
    } else if (key == "next_sequence") {
      ls >> s.next_sequence_;
    } else if (key == "state_of_charge") {
      ls >> s.soc_;
    } else if (key == "last_reading_s") {
      ls >> s.last_reading_s_;
    } else {
      throw bad("unknown key '" + key + "'");
    }
    if (!ls) throw bad("malformed value for '" + key + "'");
  }
  return s;
}

void NodeStore::take_reading(std::uint32_t unix_s, std::mt19937_64& rng) {
  const std::uint32_t t = unix_s - unix_s % 60;
  const double day = t / 86400.0;
  std::normal_distribution<double> n(0.0, 1.0);
  // Seasonal soil: moisture random-walks around 0.25 with rain-like jumps; temperature follows the
  // year and the day; conductivity rises with moisture.
  vwc_state_ = std::clamp(vwc_state_ + 0.004 * n(rng) + 0.02 * (0.25 - vwc_state_), 0.05, 0.5);
  const double temp_k = 283.15 + 8.0 * std::sin(2 * kPi * day / 365.0) +
                        2.0 * std::sin(2 * kPi * day) + 0.1 * n(rng);
  const double cond = 0.05 + 0.8 * vwc_state_ + 0.005 * n(rng);
  radio::StoredReading r;
  r.record_id = next_record_id_++;
  r.taken_time_s = t;
  r.codes = radio::SoilCodes::quantize(vwc_state_, temp_k, cond);
  records_[r.record_id] = r;
  last_reading_s_ = t;
}

std::size_t NodeStore::remove_range(std::uint32_t first, std::uint32_t last) {
  std::size_t n = 0;
  for (auto it = records_.lower_bound(first); it != records_.end() && it->first <= last;) {
    it = records_.erase(it);
    ++n;
  }
  return n;
}

void NodeStore::set_ledger(const std::string& path) {
  ledger_path_ = path;
  ledger_last_id_ = 0;
  if (path.empty()) return;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string key;
    std::uint32_t id = 0;
    if (ls >> key >> id && key == "R") ledger_last_id_ = std::max(ledger_last_id_, id);
  }
  append_ledger();
}

void NodeStore::append_ledger() const {
  if (ledger_path_.empty()) return;
  std::FILE* f = nullptr;
  for (auto it = records_.upper_bound(ledger_last_id_); it != records_.end(); ++it) {
    if (f == nullptr && (f = std::fopen(ledger_path_.c_str(), "a")) == nullptr) {
      throw std::runtime_error("cannot append to node ledger " + ledger_path_);
    }
    const radio::StoredReading& r = it->second;
    std::fprintf(f, "R %u %u %u %u %u\n", r.record_id, r.taken_time_s, r.codes.vwc, r.codes.temperature,
                 r.codes.conductivity);
    ledger_last_id_ = r.record_id;
  }
  if (f == nullptr) return;
  std::fflush(f);
  ::fsync(fileno(f));
  std::fclose(f);
}

void NodeStore::save() const {
  const std::string tmp = path_ + ".tmp";
  {
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (f == nullptr) throw std::runtime_error("cannot write node store " + tmp);
    std::fprintf(f, "ipt-node-store 1\nnode_id %u\nnext_record_id %u\nnext_sequence %u\n"
                 "state_of_charge %.6f\nlast_reading_s %u\n",
                 node_id_, next_record_id_, next_sequence_, soc_, last_reading_s_);
    for (const auto& [id, r] : records_) {
      std::fprintf(f, "R %u %u %u %u %u\n", id, r.taken_time_s, r.codes.vwc, r.codes.temperature,
                   r.codes.conductivity);
    }
    std::fflush(f);
    ::fsync(fileno(f));
    std::fclose(f);
  }
  if (std::rename(tmp.c_str(), path_.c_str()) != 0) {
    throw std::runtime_error("cannot replace node store " + path_);
  }
  const auto slash = path_.find_last_of('/');
  fsync_path(slash == std::string::npos ? "." : path_.substr(0, slash), O_RDONLY | O_DIRECTORY);
  append_ledger();
}

}  // namespace ipt::node_sim
