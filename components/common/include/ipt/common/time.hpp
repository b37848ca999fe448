// Time stamps on the wire are integer nanoseconds since the Unix epoch (CLOCK_REALTIME) so that
// hosts with synchronised clocks agree; durations inside a process use the monotonic clock.
#pragma once

#include <chrono>
#include <cstdint>

namespace ipt::time {

inline std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

inline double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace ipt::time
