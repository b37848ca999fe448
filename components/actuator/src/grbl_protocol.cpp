#include "ipt/actuator/grbl_protocol.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>

namespace ipt::actuator::grbl {

namespace {

bool parse_number(const std::string& text, double& out) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return errno == 0 && end == text.c_str() + text.size() && std::isfinite(out);
}

std::vector<std::string> split(std::string_view s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t pos = s.find(sep, start);
    out.emplace_back(s.substr(start, pos == std::string_view::npos ? std::string_view::npos : pos - start));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return out;
}

// A coordinate list of 2..6 axes (GRBL builds have 3 by default; 2-axis builds exist).
bool parse_coords(const std::string& text, std::vector<double>& out, std::string& error,
                  const std::string& field) {
  out.clear();
  for (const std::string& part : split(text, ',')) {
    double v = 0;
    if (!parse_number(part, v)) {
      error = field + " coordinate '" + part + "' is not a number";
      return false;
    }
    out.push_back(v);
  }
  if (out.size() < 2 || out.size() > 6) {
    error = field + " has " + std::to_string(out.size()) + " axes (expected 2..6)";
    return false;
  }
  return true;
}

std::optional<int> parse_prefixed_int(std::string_view line, std::string_view prefix) {
  const std::string t = trim(line);
  if (t.size() <= prefix.size() || t.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  const std::string digits = t.substr(prefix.size());
  for (char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
  }
  return std::atoi(digits.c_str());
}

}  // namespace

std::string trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\r' || s[b] == '\n' || s[b] == '\t')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\r' || s[e - 1] == '\n' || s[e - 1] == '\t')) --e;
  return std::string(s.substr(b, e - b));
}

ParseResult parse_status(std::string_view raw) {
  static const std::set<std::string> kStates = {"Idle", "Run",   "Hold", "Jog",  "Alarm",
                                                "Door", "Check", "Home", "Sleep"};
  ParseResult res;
  const std::string line = trim(raw);
  if (line.size() < 2 || line.front() != '<' || line.back() != '>') {
    res.error = "status report not enclosed in <>: '" + line + "'";
    return res;
  }
  const std::vector<std::string> fields = split(std::string_view(line).substr(1, line.size() - 2), '|');
  StatusReport r;
  // State, optionally with a substate "Hold:0".
  const std::string& st = fields[0];
  const std::size_t colon = st.find(':');
  r.state = st.substr(0, colon);
  if (kStates.count(r.state) == 0) {
    res.error = "unknown machine state '" + r.state + "' in '" + line + "'";
    return res;
  }
  if (colon != std::string::npos) {
    double sub = 0;
    if (!parse_number(st.substr(colon + 1), sub)) {
      res.error = "bad substate in '" + st + "'";
      return res;
    }
    r.substate = static_cast<int>(sub);
  }
  std::set<std::string> seen;
  for (std::size_t i = 1; i < fields.size(); ++i) {
    const std::string& f = fields[i];
    const std::size_t c = f.find(':');
    if (c == std::string::npos || c == 0) {
      res.error = "field '" + f + "' has no name:value form in '" + line + "'";
      return res;
    }
    const std::string name = f.substr(0, c);
    const std::string value = f.substr(c + 1);
    if (!seen.insert(name).second) {
      res.error = "field " + name + " repeated in '" + line + "'";
      return res;
    }
    if (name == "MPos" || name == "WPos" || name == "WCO") {
      std::vector<double>& dst = name == "MPos" ? r.mpos_mm : name == "WPos" ? r.wpos_mm : r.wco_mm;
      if (!parse_coords(value, dst, res.error, name)) return res;
      (name == "MPos" ? r.has_mpos : name == "WPos" ? r.has_wpos : r.has_wco) = true;
    } else if (name == "FS" || name == "F") {
      const std::vector<std::string> parts = split(value, ',');
      if ((name == "FS" && parts.size() != 2) || (name == "F" && parts.size() != 1) ||
          !parse_number(parts[0], r.feed_mm_min) ||
          (parts.size() == 2 && !parse_number(parts[1], r.spindle_rpm))) {
        res.error = "bad " + name + " field '" + value + "'";
        return res;
      }
      r.has_feed = true;
    } else {
      r.other[name] = value;
    }
  }
  if (!r.has_mpos && !r.has_wpos) {
    res.error = "status report carries neither MPos nor WPos: '" + line + "'";
    return res;
  }
  if (r.has_mpos && r.has_wpos) {
    res.error = "status report carries both MPos and WPos: '" + line + "'";
    return res;
  }
  res.report = std::move(r);
  return res;
}

std::optional<std::vector<double>> machine_position_mm(const StatusReport& r,
                                                       const std::vector<double>& last_wco_mm) {
  if (r.has_mpos) return r.mpos_mm;
  const std::vector<double>& wco = r.has_wco ? r.wco_mm : last_wco_mm;
  if (wco.size() != r.wpos_mm.size()) return std::nullopt;
  std::vector<double> m(r.wpos_mm.size());
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = r.wpos_mm[i] + wco[i];
  return m;
}

std::string alarm_text(int code) {
  switch (code) {
    case 1: return "Hard limit triggered. Machine position is likely lost due to sudden and immediate halt. Re-homing is highly recommended.";
    case 2: return "G-code motion target exceeds machine travel. Machine position safely retained. Alarm may be unlocked.";
    case 3: return "Reset while in motion. Grbl cannot guarantee position. Lost steps are likely. Re-homing is highly recommended.";
    case 4: return "Probe fail. The probe is not in the expected initial state before starting probe cycle.";
    case 5: return "Probe fail. Probe did not contact the workpiece within the programmed travel.";
    case 6: return "Homing fail. Reset during active homing cycle.";
    case 7: return "Homing fail. Safety door was opened during active homing cycle.";
    case 8: return "Homing fail. Cycle failed to clear limit switch when pulling off.";
    case 9: return "Homing fail. Could not find limit switch within search distance.";
    default: return "Unknown alarm";
  }
}

std::string error_text(int code) {
  switch (code) {
    case 1: return "G-code words consist of a letter and a value. Letter was not found.";
    case 2: return "Numeric value format is not valid or missing an expected value.";
    case 3: return "Grbl '$' system command was not recognized or supported.";
    case 4: return "Negative value received for an expected positive value.";
    case 5: return "Homing cycle is not enabled via settings.";
    case 8: return "Grbl '$' command cannot be used unless Grbl is IDLE.";
    case 9: return "G-code locked out during alarm or jog state.";
    case 10: return "Soft limits cannot be enabled without homing also enabled.";
    case 11: return "Max characters per line exceeded. Line was not processed and executed.";
    case 15: return "Jog target exceeds machine travel. Command ignored.";
    case 16: return "Jog command with no '=' or contains prohibited g-code.";
    case 20: return "Unsupported or invalid g-code command found in block.";
    case 22: return "Feed rate has not yet been set or is undefined.";
    case 24: return "Two G-code commands that both require the use of the XYZ axis words were detected in the block.";
    case 33: return "The motion command has an invalid target.";
    default: return "Unknown error";
  }
}

std::optional<int> parse_alarm(std::string_view line) { return parse_prefixed_int(line, "ALARM:"); }
std::optional<int> parse_error(std::string_view line) { return parse_prefixed_int(line, "error:"); }

std::optional<std::string> parse_banner(std::string_view raw) {
  const std::string line = trim(raw);
  if (line.rfind("Grbl ", 0) != 0) return std::nullopt;
  const std::size_t sp = line.find(' ', 5);
  const std::string version = line.substr(5, sp == std::string::npos ? std::string::npos : sp - 5);
  if (version.empty()) return std::nullopt;
  return version;
}

std::optional<std::pair<int, double>> parse_setting(std::string_view raw) {
  const std::string line = trim(raw);
  if (line.size() < 4 || line[0] != '$') return std::nullopt;
  const std::size_t eq = line.find('=');
  if (eq == std::string::npos || eq == 1) return std::nullopt;
  double id = 0, value = 0;
  if (!parse_number(line.substr(1, eq - 1), id) || !parse_number(line.substr(eq + 1), value)) {
    return std::nullopt;
  }
  return std::make_pair(static_cast<int>(id), value);
}

std::string jog_command(double x_mm, double y_mm, double feed_mm_min) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "$J=G53 G21 X%.3f Y%.3f F%.0f", x_mm, y_mm, feed_mm_min);
  return buf;
}

}  // namespace ipt::actuator::grbl
