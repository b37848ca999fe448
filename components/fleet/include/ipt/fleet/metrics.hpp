// Prometheus metrics of the monitor: counters (_total), lag summaries in seconds, gauges.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace ipt::fleet {

// Quantiles over the most recent N values (a sliding window, so the summary follows the present).
class Window {
 public:
  explicit Window(std::size_t capacity = 2048) : capacity_(capacity) {}
  void add(double v);
  // q in [0, 1]; NaN when empty.
  double quantile(double q) const;
  double max() const;
  std::size_t size() const;
  std::vector<double> values() const;

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::deque<double> values_;
};

class Metrics {
 public:
  void sample_received(const std::string& topic, double lag_s);
  void mission_finished(const std::string& outcome);
  void soil_records_stored(int n) { soil_records_.fetch_add(n); }
  void ack_sent() { acks_.fetch_add(1); }
  void event_dropped() { dropped_.fetch_add(1); }
  void http_request(int status);
  void db_commit(double seconds);

  // Extra gauges computed at render time: name -> (help, value).
  using GaugeFn = std::function<std::vector<std::pair<std::string, double>>()>;
  void set_gauges(GaugeFn fn) { gauges_ = std::move(fn); }

  std::string render() const;

  std::uint64_t samples_total(const std::string& topic) const;
  // Lag window of one topic (for tests and the bench); empty when the topic was never seen.
  std::vector<double> lag_values(const std::string& topic) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t> samples_;
  std::map<std::string, Window> lag_;
  std::map<std::string, std::uint64_t> missions_;
  std::map<int, std::uint64_t> http_;
  std::uint64_t commits_{0};
  double commit_seconds_sum_{0};
  double last_commit_s_{0};
  std::atomic<std::uint64_t> soil_records_{0};
  std::atomic<std::uint64_t> acks_{0};
  std::atomic<std::uint64_t> dropped_{0};
  GaugeFn gauges_;
};

// Resident set size of this process, bytes (from /proc/self/statm); 0 when unavailable.
double resident_memory_bytes();
// Resident set size of another process, bytes; 0 when it is gone.
double resident_memory_bytes(int pid);

}  // namespace ipt::fleet
