// ipt-bench dds-loop: the project's request/answer round trips against a raw Fast DDS echo with the
// same generated types and the same QoS roles, in one run on one domain.
//   - measurement: MeasurementRequest -> MeasurementAnswer through a real ipt-sensor (sim driver;
//     window_s 0, answered REJECTED at once: the protocol path, the averaging window excluded);
//   - gantry: GantryCommand -> the GantryState that answers it, through a real ipt-actuator (sim;
//     a MOVE_TO outside the workspace, REFUSED at once: no motion).
// The echo (`ipt-bench dds-echo`, a child process) answers both from its DDS listener thread.
// Rounds alternate between the four paths so that both see the same load.
#pragma once

#include <cstdint>
#include <string>

namespace ipt::dds::bench {

struct LoopOptions {
  std::string bin_dir;        // where ipt-bench, ipt-sensor and ipt-actuator are
  std::string profiles_path;  // QoS profiles (the project's)
  std::string qos_set;        // "" = default set
  int domain_id{0};
  int rounds{1000};           // per path
  double timeout_s{1.0};      // one round trip; a later answer counts as lost
};

// Runs the benchmark, prints a table (p50/p95/p99/max per path, project/echo at p50); returns 0,
// or 1 when a responder never answered.
int run_loop(const LoopOptions& o);

// The echo: answers vehicle `vehicle_id` until SIGINT/SIGTERM.
int run_echo(const std::string& profiles_path, const std::string& qos_set, int domain_id, const std::string& vehicle_id);

}  // namespace ipt::dds::bench
