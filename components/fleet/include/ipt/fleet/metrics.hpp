// Prometheus metrics of the monitor (text exposition format 0.0.4): counters (_total), the ingest
// lag as a cumulative histogram in seconds, the commit time as a summary, gauges. Every family has
// HELP and TYPE; every counter, bucket, _sum and _count only grows while the monitor runs.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace ipt::fleet {

// A Prometheus histogram: cumulative counts of observations <= each upper bound (and +Inf), their
// sum and their count, all since construction. Unlike quantiles over a sliding window, none of them
// ever falls, so rate() and histogram_quantile() read them correctly. Not locked: Metrics is.
class Histogram {
 public:
  // Finite upper bounds in increasing order, +Inf implied; throws std::invalid_argument otherwise.
  explicit Histogram(std::vector<double> upper_bounds);
  // NaN, infinite and negative values are not counted (they would poison or lower _sum).
  void observe(double v);
  const std::vector<double>& upper_bounds() const { return bounds_; }
  // Observations <= upper_bounds()[i]; one more entry at the end for +Inf (== count()).
  std::vector<std::uint64_t> cumulative_counts() const;
  double sum() const { return sum_; }
  std::uint64_t count() const { return count_; }

 private:
  std::vector<double> bounds_;
  std::vector<std::uint64_t> per_bucket_;  // not cumulative; the last one is above every bound
  double sum_{0};
  std::uint64_t count_{0};
};

// Ingest lag bucket bounds [s]: 1 ms to 10 s, around the monitor's ~5 ms p95 and the 1 s target.
const std::vector<double>& ingest_lag_buckets_s();

class Metrics {
 public:
  // lag_s below 0 (a source clock ahead of this host's) is counted as 0, so _sum never falls.
  void sample_received(const std::string& topic, double lag_s);
  void mission_finished(const std::string& outcome);
  void soil_records_stored(int n) { soil_records_.fetch_add(n); }
  void ack_sent() { acks_.fetch_add(1); }
  void event_dropped() { dropped_.fetch_add(1); }
  void http_request(int status);
  void db_commit(double seconds);
  // The history store's health: a failed commit (disk full, read-only, I/O error) marks it
  // failing until the next good one. /healthz answers 503 meanwhile; /metrics has
  // ipt_fleet_store_failing and ipt_fleet_store_failures_total.
  void store_failed(const std::string& why, double now_s);
  void store_ok();
  struct StoreHealth {
    bool failing{false};
    std::string error;     // the last failure's text
    double since_s{0.0};   // monotonic time of the first failure in a row
    std::uint64_t failures{0};
  };
  StoreHealth store_health() const;

  // Extra gauges computed at render time. name may carry labels ("x{a=\"b\"}"); the samples of one
  // family are adjacent, and the first one's help is the family's HELP.
  struct Gauge {
    std::string name;
    std::string help;
    double value;
  };
  using GaugeFn = std::function<std::vector<Gauge>()>;
  void set_gauges(GaugeFn fn) { gauges_ = std::move(fn); }

  std::string render() const;

  std::uint64_t samples_total(const std::string& topic) const;
  // Ingest lag histogram of one topic (a copy); count 0 when the topic was never seen.
  Histogram lag_histogram(const std::string& topic) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t> samples_;
  std::map<std::string, Histogram> lag_;
  std::map<std::string, std::uint64_t> missions_;
  std::map<int, std::uint64_t> http_;
  std::uint64_t commits_{0};
  double commit_seconds_sum_{0};
  std::atomic<std::uint64_t> soil_records_{0};
  std::atomic<std::uint64_t> acks_{0};
  std::atomic<std::uint64_t> dropped_{0};
  GaugeFn gauges_;
  StoreHealth store_;
};

// Resident set size of this process, bytes (from /proc/self/statm); 0 when unavailable.
double resident_memory_bytes();
// Resident set size of another process, bytes; 0 when it is gone.
double resident_memory_bytes(int pid);

}  // namespace ipt::fleet
