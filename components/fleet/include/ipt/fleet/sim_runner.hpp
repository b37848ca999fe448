// Runs the fleet simulator on the wall clock and publishes its records over DDS from one
// participant (keyed instances per vehicle and node), consuming NodeDataAck like the bridge.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "ipt/dds/dds.hpp"
#include "ipt/fleet/sim.hpp"

namespace ipt::fleet {

struct SimRunOptions {
  SimParams params;
  std::uint64_t seed{1};
  double tick_s{0.05};
  double duration_s{0};   // 0 = until stop
  double linger_s{0};     // after the mission quota: keep publishing this long (0 = stay)
  std::string truth_path;
  int max_instances{4096};
};

SimRunOptions sim_run_options(const ipt::config::Config& cfg);

struct SimRunStats {
  std::uint64_t samples_written{0};
  std::uint64_t writes_refused{0};
  std::uint64_t acks_received{0};
  std::size_t missions_finished{0};
};

// Blocks until `stop` becomes true, shutdown is requested, duration_s elapses, or the quota is
// done and linger_s elapsed. Writes the truth file (if configured) before returning.
SimRunStats run_sim(const SimRunOptions& options, ipt::dds::Participant& participant,
                    const std::atomic<bool>& stop);

}  // namespace ipt::fleet
