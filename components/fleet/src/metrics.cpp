#include "ipt/fleet/metrics.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace ipt::fleet {

Histogram::Histogram(std::vector<double> upper_bounds) : bounds_(std::move(upper_bounds)) {
  for (std::size_t i = 0; i < bounds_.size(); ++i) {
    if (!std::isfinite(bounds_[i]) || (i > 0 && !(bounds_[i] > bounds_[i - 1]))) {
      throw std::invalid_argument("histogram bucket bounds must be finite and strictly increasing (bound " +
                                  std::to_string(i) + " is " + std::to_string(bounds_[i]) + ")");
    }
  }
  per_bucket_.assign(bounds_.size() + 1, 0);
}

void Histogram::observe(double v) {
  if (!std::isfinite(v) || v < 0) return;
  // First bound >= v: "le" buckets are inclusive.
  const auto i = static_cast<std::size_t>(std::lower_bound(bounds_.begin(), bounds_.end(), v) - bounds_.begin());
  ++per_bucket_[i];
  sum_ += v;
  ++count_;
}

std::vector<std::uint64_t> Histogram::cumulative_counts() const {
  std::vector<std::uint64_t> c(per_bucket_.size());
  std::uint64_t acc = 0;
  for (std::size_t i = 0; i < per_bucket_.size(); ++i) c[i] = acc += per_bucket_[i];
  return c;
}

const std::vector<double>& ingest_lag_buckets_s() {
  static const std::vector<double> b{0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10};
  return b;
}

void Metrics::sample_received(const std::string& topic, double lag_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++samples_[topic];
  lag_.try_emplace(topic, ingest_lag_buckets_s()).first->second.observe(std::max(0.0, lag_s));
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
  commit_seconds_sum_ += std::max(0.0, seconds);
}

std::uint64_t Metrics::samples_total(const std::string& topic) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = samples_.find(topic);
  return it == samples_.end() ? 0 : it->second;
}

Histogram Metrics::lag_histogram(const std::string& topic) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = lag_.find(topic);
  return it == lag_.end() ? Histogram(ingest_lag_buckets_s()) : it->second;
}

namespace {
// The shortest of 15-17 significant digits that reads back as v (so le="0.1", not
// 0.10000000000000001, and a large counter-like sum loses nothing); infinities as +Inf/-Inf.
std::string num(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  std::string s;
  for (int digits = 15; digits <= 17; ++digits) {
    std::ostringstream o;
    o.precision(digits);
    o << v;
    s = o.str();
    if (std::strtod(s.c_str(), nullptr) == v) break;
  }
  return s;
}

// Label values escape backslash, double quote and newline; HELP text backslash and newline.
std::string escape(const std::string& s, bool quote) {
  std::string r;
  for (char c : s) {
    if (c == '\\') r += "\\\\";
    else if (c == '\n') r += "\\n";
    else if (c == '"' && quote) r += "\\\"";
    else r += c;
  }
  return r;
}

std::string label(const std::string& value) { return "\"" + escape(value, true) + "\""; }
}  // namespace

std::string Metrics::render() const {
  std::ostringstream o;
  std::lock_guard<std::mutex> lock(mutex_);
  o << "# HELP ipt_fleet_samples_received_total DDS samples received by the monitor, per topic.\n"
       "# TYPE ipt_fleet_samples_received_total counter\n";
  for (const auto& [t, n] : samples_) o << "ipt_fleet_samples_received_total{topic=" << label(t) << "} " << n << "\n";
  o << "# HELP ipt_fleet_ingest_lag_seconds Time from a sample's source time to its being applied in the "
       "monitor's memory (visible in the API), per topic, since the monitor started; a negative lag (source "
       "clock ahead) counts as 0.\n"
       "# TYPE ipt_fleet_ingest_lag_seconds histogram\n";
  for (const auto& [t, h] : lag_) {
    const std::vector<std::uint64_t> c = h.cumulative_counts();
    const std::string topic = "topic=" + label(t);
    for (std::size_t i = 0; i < c.size(); ++i) {
      const std::string le = i < h.upper_bounds().size() ? num(h.upper_bounds()[i]) : "+Inf";
      o << "ipt_fleet_ingest_lag_seconds_bucket{" << topic << ",le=\"" << le << "\"} " << c[i] << "\n";
    }
    o << "ipt_fleet_ingest_lag_seconds_sum{" << topic << "} " << num(h.sum()) << "\n";
    o << "ipt_fleet_ingest_lag_seconds_count{" << topic << "} " << h.count() << "\n";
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
  o << "# HELP ipt_fleet_store_failing 1 while history commits fail (disk full, read-only), else 0.\n"
       "# TYPE ipt_fleet_store_failing gauge\n"
    << "ipt_fleet_store_failing " << (store_.failing ? 1 : 0) << "\n"
    << "# HELP ipt_fleet_store_failures_total History commits (or transaction starts) that failed.\n"
       "# TYPE ipt_fleet_store_failures_total counter\n"
    << "ipt_fleet_store_failures_total " << store_.failures << "\n";
  o << "# HELP ipt_fleet_db_commit_seconds Time spent committing history transactions.\n"
       "# TYPE ipt_fleet_db_commit_seconds summary\n"
    << "ipt_fleet_db_commit_seconds_sum " << num(commit_seconds_sum_) << "\n"
    << "ipt_fleet_db_commit_seconds_count " << commits_ << "\n";
  if (gauges_) {
    std::string last_base;
    for (const Gauge& g : gauges_()) {
      const std::string base = g.name.substr(0, g.name.find('{'));
      if (base != last_base) {
        o << "# HELP " << base << " " << escape(g.help, false) << "\n# TYPE " << base << " gauge\n";
      }
      last_base = base;
      o << g.name << " " << num(g.value) << "\n";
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

void Metrics::store_failed(const std::string& why, double now_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!store_.failing) store_.since_s = now_s;
  store_.failing = true;
  store_.error = why;
  ++store_.failures;
}

void Metrics::store_ok() {
  std::lock_guard<std::mutex> lock(mutex_);
  store_.failing = false;
}

Metrics::StoreHealth Metrics::store_health() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return store_;
}

}  // namespace ipt::fleet
