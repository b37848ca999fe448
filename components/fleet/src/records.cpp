#include "ipt/fleet/records.hpp"

#include <algorithm>
#include <cctype>

namespace ipt::fleet {

namespace {
constexpr const char* kPhaseNames[] = {"IDLE", "ALIGNING", "CHARGING", "COLLECTING",
                                       "CHARACTERIZING", "DONE", "FAILED", "ABORTED"};
}

const char* phase_name(Phase p) {
  const int i = static_cast<int>(p);
  return (i >= 0 && i < 8) ? kPhaseNames[i] : "UNKNOWN";
}

bool phase_terminal(Phase p) {
  return p == Phase::kDone || p == Phase::kFailed || p == Phase::kAborted;
}

bool parse_phase(const std::string& name, Phase& out) {
  std::string up = name;
  std::transform(up.begin(), up.end(), up.begin(), [](unsigned char c) { return std::toupper(c); });
  for (int i = 0; i < 8; ++i) {
    if (up == kPhaseNames[i]) {
      out = static_cast<Phase>(i);
      return true;
    }
  }
  return false;
}

const char* gantry_phase_name(int phase) {
  static constexpr const char* kNames[] = {"UNKNOWN", "SETTLED", "MOVING", "HOMING", "FAULT"};
  return (phase >= 0 && phase < 5) ? kNames[phase] : "UNKNOWN";
}

const char* run_state_name(int state) {
  static constexpr const char* kNames[] = {"IDLE", "RUNNING", "CONVERGED", "FAILED", "CANCELLED"};
  return (state >= 0 && state < 5) ? kNames[state] : "UNKNOWN";
}

}  // namespace ipt::fleet
