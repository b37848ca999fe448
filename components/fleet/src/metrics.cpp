#include "ipt/fleet/metrics.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace ipt::fleet {

void Window::add(double v) {
  std::lock_guard<std::mutex> lock(mutex_);
  values_.push_back(v);
  while (values_.size() > capacity_) values_.pop_front();
}

double Window::quantile(double q) const {
  std::vector<double> v = values();
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = static_cast<std::size_t>(std::ceil(pos));
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

double Window::max() const {
  std::vector<double> v = values();
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return *std::max_element(v.begin(), v.end());
}

std::size_t Window::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return values_.size();
}

std::vector<double> Window::values() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {values_.begin(), values_.end()};
}

void Metrics::sample_received(const std::string& topic, double lag_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++samples_[topic];
  lag_[topic].add(lag_s);
}

void Metrics::mission_finished(const std::string& outcome) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++missions_[outcome];
}

void Metrics::http_request(int status) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++http_[status];
}

void Metrics::db_commit(double seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++commits_;
  commit_seconds_sum_ += seconds;
  last_commit_s_ = seconds;
}

std::uint64_t Metrics::samples_total(const std::string& topic) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = samples_.find(topic);
  return it == samples_.end() ? 0 : it->second;
}

std::vector<double> Metrics::lag_values(const std::string& topic) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = lag_.find(topic);
  return it == lag_.end() ? std::vector<double>{} : it->second.values();
}

namespace {
std::string num(double v) {
  if (std::isnan(v)) return "NaN";
  std::ostringstream o;
  o.precision(9);
  o << v;
  return o.str();
}
}  // namespace

std::string Metrics::render() const {
  std::ostringstream o;
  std::lock_guard<std::mutex> lock(mutex_);
  o << "# HELP ipt_fleet_samples_received_total DDS samples received by the monitor, per topic.\n"
       "# TYPE ipt_fleet_samples_received_total counter\n";
  for (const auto& [t, n] : samples_) o << "ipt_fleet_samples_received_total{topic=\"" << t << "\"} " << n << "\n";
  o << "# HELP ipt_fleet_ingest_lag_seconds Time from a sample's source time to its being visible in "
       "the monitor's API (last 2048 samples per topic).\n"
       "# TYPE ipt_fleet_ingest_lag_seconds summary\n";
  for (const auto& [t, w] : lag_) {
    for (double q : {0.5, 0.95, 0.99}) {
      o << "ipt_fleet_ingest_lag_seconds{topic=\"" << t << "\",quantile=\"" << q << "\"} "
        << num(w.quantile(q)) << "\n";
    }
    const std::vector<double> v = w.values();
    double sum = 0;
    for (double x : v) sum += x;
    o << "ipt_fleet_ingest_lag_seconds_sum{topic=\"" << t << "\"} " << num(sum) << "\n";
    o << "ipt_fleet_ingest_lag_seconds_count{topic=\"" << t << "\"} " << v.size() << "\n";
  }
  o << "# HELP ipt_fleet_missions_total Missions that reached a terminal phase since the monitor "
       "started, by outcome.\n# TYPE ipt_fleet_missions_total counter\n";
  for (const char* outcome : {"DONE", "FAILED", "ABORTED"}) {
    auto it = missions_.find(outcome);
    o << "ipt_fleet_missions_total{outcome=\"" << outcome << "\"} "
      << (it == missions_.end() ? 0 : it->second) << "\n";
  }
  o << "# HELP ipt_fleet_soil_records_stored_total Soil records newly written to the history.\n"
       "# TYPE ipt_fleet_soil_records_stored_total counter\n"
    << "ipt_fleet_soil_records_stored_total " << soil_records_.load() << "\n";
  o << "# HELP ipt_fleet_node_data_acks_sent_total NodeDataAck samples published after commit.\n"
       "# TYPE ipt_fleet_node_data_acks_sent_total counter\n"
    << "ipt_fleet_node_data_acks_sent_total " << acks_.load() << "\n";
  o << "# HELP ipt_fleet_events_dropped_total Samples dropped because the ingest queue was full.\n"
       "# TYPE ipt_fleet_events_dropped_total counter\n"
    << "ipt_fleet_events_dropped_total " << dropped_.load() << "\n";
  o << "# HELP ipt_fleet_http_requests_total HTTP requests answered, by status code.\n"
       "# TYPE ipt_fleet_http_requests_total counter\n";
  for (const auto& [code, n] : http_) o << "ipt_fleet_http_requests_total{code=\"" << code << "\"} " << n << "\n";
  o << "# HELP ipt_fleet_db_commit_seconds Time spent committing history transactions.\n"
       "# TYPE ipt_fleet_db_commit_seconds summary\n"
    << "ipt_fleet_db_commit_seconds_sum " << num(commit_seconds_sum_) << "\n"
    << "ipt_fleet_db_commit_seconds_count " << commits_ << "\n";
  if (gauges_) {
    std::string last_base;
    for (const auto& [name, value] : gauges_()) {
      const std::string base = name.substr(0, name.find('{'));
      if (base != last_base) o << "# TYPE " << base << " gauge\n";
      last_base = base;
      o << name << " " << num(value) << "\n";
    }
  }
  return o.str();
}

double resident_memory_bytes(int pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/statm");
  long size = 0, resident = 0;
  if (!(f >> size >> resident)) return 0.0;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

double resident_memory_bytes() { return resident_memory_bytes(static_cast<int>(getpid())); }

}  // namespace ipt::fleet
