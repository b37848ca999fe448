// Hands work from DDS listener threads to the component's one executor thread, so the state
// machines never need locks and never run inside a DDS callback, and the thread wakes the moment
// work arrives (no polling). Used by every DDS node (estimator, mission, sensor, actuator).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>

namespace ipt {

class EventQueue {
 public:
  void post(std::function<void()> fn) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.size() >= kMaxQueued) queue_.pop_front();  // never grow without bound
      queue_.push_back(std::move(fn));
    }
    cv_.notify_one();
  }
  // Runs everything queued, waiting up to `timeout` for the first item.
  template <class Rep, class Period>
  void run_for(std::chrono::duration<Rep, Period> timeout) {
    std::deque<std::function<void()>> batch;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, timeout, [&] { return !queue_.empty(); });
      batch.swap(queue_);
    }
    for (auto& fn : batch) fn();
  }

 private:
  static constexpr std::size_t kMaxQueued = 4096;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
};

}  // namespace ipt
