#include "ipt/fleet/ingest.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "ipt/common/time.hpp"

namespace ipt::fleet {

const char* topic_label(const Event& e) {
  static constexpr const char* kNames[] = {"MissionStatus", "AlignmentEstimate", "ParticleCloud",
                                           "GantryState",   "NodeStatus",        "NodeData"};
  return kNames[e.index()];
}

std::int64_t source_time_of(const Event& e) {
  return std::visit([](const auto& r) { return r.source_time_ns; }, e);
}

Ingest::Ingest(MonitorCore& core, Metrics& metrics, IngestOptions options, AckFn on_ack)
    : core_(core), metrics_(metrics), options_(options), on_ack_(std::move(on_ack)) {}

Ingest::~Ingest() { stop(); }

bool Ingest::push(Event e) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.size() >= options_.max_queue) {
      metrics_.event_dropped();
      return false;
    }
    queue_.push_back(std::move(e));
  }
  cv_.notify_one();
  return true;
}

void Ingest::start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { run(); });
}

void Ingest::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
}

std::size_t Ingest::queue_depth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return queue_.size();
}

void Ingest::run() {
  using clock = std::chrono::steady_clock;
  const auto commit_period = std::chrono::duration<double>(options_.commit_period_s);
  const auto prune_period = std::chrono::duration<double>(options_.prune_period_s);
  auto last_prune = clock::now();
  std::vector<NodeDataAckOut> acks;
  bool in_tx = false;
  auto tx_start = clock::now();
  std::uint64_t store_errors = 0;

  auto commit = [&] {
    if (!in_tx) return;
    const auto t0 = clock::now();
    try {
      core_.store().commit();
      if (metrics_.store_health().failing) spdlog::warn("history commits succeed again");
      metrics_.store_ok();
    } catch (const std::exception& ex) {
      // Acks are withheld: the bridge re-sends and the records are stored next time.
      if (store_errors++ % 100 == 0) spdlog::error("history commit failed: {}", ex.what());
      metrics_.store_failed(ex.what(), ipt::time::monotonic_s());
      acks.clear();
    }
    in_tx = false;
    metrics_.db_commit(std::chrono::duration<double>(clock::now() - t0).count());
    for (const NodeDataAckOut& a : acks) {
      on_ack_(a);
      metrics_.ack_sent();
    }
    acks.clear();
  };

  for (;;) {
    std::deque<Event> batch;
    bool stopping = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      const auto deadline = in_tx ? tx_start + commit_period : clock::now() + commit_period;
      cv_.wait_until(lock, std::chrono::time_point_cast<clock::duration>(deadline),
                     [&] { return stop_ || !queue_.empty(); });
      batch.swap(queue_);
      stopping = stop_;
    }
    for (Event& e : batch) {
      if (!in_tx) {
        try {
          core_.store().begin();
        } catch (const std::exception& ex) {
          if (store_errors++ % 100 == 0) spdlog::error("history begin failed: {}", ex.what());
          metrics_.store_failed(ex.what(), ipt::time::monotonic_s());
        }
        in_tx = true;
        tx_start = clock::now();
      }
      try {
        core_.apply(e, acks);
      } catch (const std::exception& ex) {
        if (store_errors++ % 100 == 0) spdlog::error("history write failed ({}): {}", topic_label(e), ex.what());
      }
      const double lag_s = static_cast<double>(ipt::time::now_ns() - source_time_of(e)) * 1e-9;
      metrics_.sample_received(topic_label(e), lag_s);
    }
    if (in_tx && (clock::now() - tx_start >= commit_period || stopping)) commit();
    if (!in_tx && clock::now() - last_prune >= prune_period) {
      last_prune = clock::now();
      try {
        core_.store().begin();
        core_.store().prune();
        core_.store().commit();
      } catch (const std::exception& ex) {
        spdlog::warn("history prune failed: {}", ex.what());
      }
    }
    if (stopping) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.empty()) break;
    }
  }
  commit();
}

}  // namespace ipt::fleet
