// GRBL 1.1 serial protocol pieces with no I/O: status report parsing, alarm and error texts,
// settings lines, banner and jog formatting. Units on the wire are mm and mm/min (G21).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ipt::actuator::grbl {

// Realtime commands (single bytes, no newline, act immediately).
inline constexpr char kStatusQuery = '?';
inline constexpr char kFeedHold = '!';
inline constexpr char kCycleStart = '~';
inline constexpr char kSoftReset = 0x18;
inline constexpr char kJogCancel = static_cast<char>(0x85);

// One `<State|Field:..|...>` report. Positions in mm.
struct StatusReport {
  std::string state;      // Idle, Run, Hold, Jog, Alarm, Door, Check, Home, Sleep
  int substate{-1};       // Hold:0 / Door:1 ..., -1 when absent
  bool has_mpos{false};
  bool has_wpos{false};
  bool has_wco{false};
  std::vector<double> mpos_mm;
  std::vector<double> wpos_mm;
  std::vector<double> wco_mm;
  bool has_feed{false};
  double feed_mm_min{0.0};
  double spindle_rpm{0.0};
  std::map<std::string, std::string> other;  // Bf, Ln, Pn, Ov, A, ...: kept raw
};

struct ParseResult {
  std::optional<StatusReport> report;
  std::string error;  // why the line was rejected (empty on success)
};

// Parses one status line (with or without trailing CR/LF). Fields may come in any order. A line is
// rejected when it is not enclosed in <>, has an unknown state, a field without ':', a non-numeric
// or wrongly sized coordinate list, or neither MPos nor WPos.
ParseResult parse_status(std::string_view line);

// Machine position in mm: MPos directly, or WPos + WCO (using `last_wco_mm` when the report carries
// none; GRBL sends WCO only every 10-30 reports). Empty when not computable.
std::optional<std::vector<double>> machine_position_mm(const StatusReport& r,
                                                       const std::vector<double>& last_wco_mm);

// Texts from the GRBL 1.1 documentation (alarm_codes / error_codes csv).
std::string alarm_text(int code);
std::string error_text(int code);

// "ALARM:3" -> 3, "error:15" -> 15; nullopt when the line is not of that form.
std::optional<int> parse_alarm(std::string_view line);
std::optional<int> parse_error(std::string_view line);
// "Grbl 1.1h ['$' for help]" -> "1.1h"; nullopt for other lines.
std::optional<std::string> parse_banner(std::string_view line);
// "$130=800.000" -> {130, 800.0}.
std::optional<std::pair<int, double>> parse_setting(std::string_view line);

// "$J=G53 G21 Y-600.000 F1800": machine coordinates (G53 is allowed in a jog line,
// gcode.c; doc/markdown/jogging.md), mm, mm/min.
std::string jog_command(double x_mm, double y_mm, double feed_mm_min);

std::string trim(std::string_view s);

}  // namespace ipt::actuator::grbl
