// Bounds of an operator's MissionCommand, checked twice: ipt-missionctl refuses a bad option with
// a usage error (64) before anything is sent, and ipt-mission refuses a bad command that arrives
// over DDS from any publisher (the mission ends FAILED at once, result "rejected", the reason in
// MissionStatus.error_text). Nothing out of range is clamped, truncated or replaced by a default:
// only the documented 0 (target_energy_j) and 0,0 (distal prior) mean "the mission's config".
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

#include "ipt/mission/mission_machine.hpp"

namespace ipt::mission {

// Largest target energy a command may ask for. A buried node stores far less (the node twin's
// cell: battery.capacity_j 3000 J, so this is 33 full charges); anything above it is a typo
// (issue 12: 1e308 charged until charging.timeout_s ran out). It also bounds target_energy_j
// in the mission's config.
inline constexpr double kMaxTargetEnergyJ = 1e5;
// The h prior's range, as the mission's distal_min_m / distal_max_m config (the estimator's
// prior grid covers it).
inline constexpr double kMaxDistalM = 0.5;

inline std::string number_text(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

inline bool target_energy_ok(double j) {
  return j == 0.0 || (std::isfinite(j) && j > 0.0 && j <= kMaxTargetEnergyJ);
}
inline std::string target_energy_expected() {
  return "expected 0 (the mission's default) or a finite value in (0, " + number_text(kMaxTargetEnergyJ) + "] J";
}
// "" when valid; else "<name> = <value>: expected ...".
inline std::string target_energy_error(double j, const std::string& name = "target_energy_j") {
  return target_energy_ok(j) ? "" : name + " = " + number_text(j) + ": " + target_energy_expected();
}

inline std::string distal_error(double min_m, double max_m, const std::string& name = "distal_min_m/distal_max_m") {
  const auto ok = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= kMaxDistalM; };
  const std::string value = name + " = " + number_text(min_m) + ", " + number_text(max_m);
  if (!ok(min_m) || !ok(max_m)) {
    return value + ": expected finite values in [0, " + number_text(kMaxDistalM) + "] m (0, 0 = the mission's default)";
  }
  if (min_m > max_m) return value + ": expected min <= max";
  return "";
}

// The checks ipt-mission applies to every command but ABORT (which carries nothing to check).
inline std::string command_error(const Command& c) {
  if (c.kind == CommandKind::kUnknown) return "kind: not one of RECHARGE, ALIGN, CHARGE, CHARACTERIZE, ABORT";
  if (std::string e = target_energy_error(c.target_energy_j); !e.empty()) return e;
  if (std::string e = distal_error(c.distal_min_m, c.distal_max_m); !e.empty()) return e;
  return "";
}

}  // namespace ipt::mission
