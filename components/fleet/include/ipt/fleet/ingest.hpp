// The monitor's ingest thread: DDS callbacks push records into a bounded queue; one thread applies
// them to the in-memory view at once (so the dashboard lags the fleet by queueing only) and to the
// history in transactions committed every `commit_period_s`. NodeData acknowledgements are
// published only after the transaction holding those records committed (end-to-end ack).
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

#include "ipt/fleet/metrics.hpp"
#include "ipt/fleet/monitor_core.hpp"
#include "ipt/fleet/records.hpp"

namespace ipt::fleet {

struct IngestOptions {
  double commit_period_s{0.2};
  double prune_period_s{60.0};
  std::size_t max_queue{200000};  // beyond this, new records are dropped (and counted)
};

class Ingest {
 public:
  using AckFn = std::function<void(const NodeDataAckOut&)>;
  Ingest(MonitorCore& core, Metrics& metrics, IngestOptions options, AckFn on_ack);
  ~Ingest();
  Ingest(const Ingest&) = delete;
  Ingest& operator=(const Ingest&) = delete;

  // Thread-safe; returns false when the record was dropped (queue full).
  bool push(Event e);
  void start();
  // Applies what is queued, commits, sends pending acks, stops the thread.
  void stop();
  std::size_t queue_depth() const;

 private:
  void run();
  MonitorCore& core_;
  Metrics& metrics_;
  IngestOptions options_;
  AckFn on_ack_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Event> queue_;
  bool stop_{false};
  std::thread thread_;
};

// Topic label of a record, for metrics.
const char* topic_label(const Event& e);
std::int64_t source_time_of(const Event& e);

}  // namespace ipt::fleet
