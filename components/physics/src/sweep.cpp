#include "ipt/physics/sweep.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace ipt::physics {

namespace {

const std::array<const char*, 5> kColumns = {"distal_m", "lateral_m", "input_current_a",
                                             "rectified_voltage_v", "repeat"};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(line);
  while (std::getline(in, cur, ',')) out.push_back(trim(cur));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

[[noreturn]] void fail(const std::string& origin, int line, const std::string& msg) {
  throw SweepFormatError(origin + ":" + std::to_string(line) + ": " + msg);
}

double parse_number(const std::string& text, const std::string& origin, int line, int col,
                    const char* name) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v)) {
    fail(origin, line, "column " + std::to_string(col) + " (" + name + "): '" + text +
                           "' is not a number");
  }
  return v;
}

}  // namespace

std::vector<SweepSample> parse_sweep_csv(const std::string& text, const std::string& origin) {
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  std::array<int, 5> index{-1, -1, -1, -1, -1};  // field position of each column
  bool have_header = false;
  std::vector<SweepSample> out;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = split(line);
    if (!have_header) {
      for (std::size_t f = 0; f < fields.size(); ++f) {
        const auto it = std::find_if(kColumns.begin(), kColumns.end(),
                                     [&](const char* c) { return fields[f] == c; });
        if (it == kColumns.end()) {
          fail(origin, line_no, "header column " + std::to_string(f + 1) + " '" + fields[f] +
                                    "' is not one of distal_m, lateral_m, input_current_a, "
                                    "rectified_voltage_v, repeat");
        }
        const auto c = static_cast<std::size_t>(it - kColumns.begin());
        if (index[c] >= 0) fail(origin, line_no, std::string("header names column '") + kColumns[c] + "' twice");
        index[c] = static_cast<int>(f);
      }
      for (std::size_t c = 0; c < kColumns.size(); ++c) {
        if (index[c] < 0) fail(origin, line_no, std::string("header lacks column '") + kColumns[c] + "'");
      }
      have_header = true;
      continue;
    }
    if (fields.size() != kColumns.size()) {
      fail(origin, line_no, "expected 5 fields, got " + std::to_string(fields.size()));
    }
    double v[5];
    for (std::size_t c = 0; c < kColumns.size(); ++c) {
      v[c] = parse_number(fields[index[c]], origin, line_no, index[c] + 1, kColumns[c]);
    }
    SweepSample s;
    s.distal_m = v[0];
    s.lateral_m = v[1];
    s.input_current_a = v[2];
    s.rectified_voltage_v = v[3];
    if (!(s.distal_m > 0.0)) {
      fail(origin, line_no, "column " + std::to_string(index[0] + 1) + " (distal_m): must be > 0");
    }
    if (s.lateral_m < 0.0) {
      fail(origin, line_no, "column " + std::to_string(index[1] + 1) + " (lateral_m): must be >= 0");
    }
    if (v[4] < 0.0 || v[4] != std::floor(v[4]) || v[4] > 1e6) {
      fail(origin, line_no, "column " + std::to_string(index[4] + 1) + " (repeat): '" +
                                fields[index[4]] + "' is not a non-negative integer");
    }
    s.repeat = static_cast<int>(v[4]);
    out.push_back(s);
  }
  if (!have_header) fail(origin, line_no, "no header line (file is empty or only comments)");
  if (out.empty()) fail(origin, line_no, "no data lines after the header");
  return out;
}

std::vector<SweepSample> read_sweep_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open sweep file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_sweep_csv(ss.str(), path);
}

void write_sweep_csv(const std::string& path, const std::vector<SweepSample>& samples,
                     const std::string& comment) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write sweep file '" + path + "'");
  if (!comment.empty()) {
    std::istringstream c(comment);
    std::string l;
    while (std::getline(c, l)) out << "# " << l << "\n";
  }
  out << "distal_m,lateral_m,input_current_a,rectified_voltage_v,repeat\n";
  char buf[160];
  for (const SweepSample& s : samples) {
    std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.6f,%.4f,%d\n", s.distal_m, s.lateral_m,
                  s.input_current_a, s.rectified_voltage_v, s.repeat);
    out << buf;
  }
  if (!out) throw std::runtime_error("error writing sweep file '" + path + "'");
}

std::vector<SweepPlane> average_sweeps(const std::vector<SweepSample>& samples) {
  struct Acc {
    double lateral = 0, cur = 0, vol = 0;
    int n = 0;
  };
  std::map<long long, std::map<long long, Acc>> grid;
  std::map<long long, std::map<int, bool>> repeats;
  for (const SweepSample& s : samples) {
    const long long hk = std::llround(s.distal_m * 1e4);
    const long long rk = std::llround(s.lateral_m * 1e6);
    Acc& a = grid[hk][rk];
    a.lateral += s.lateral_m;
    a.cur += s.input_current_a;
    a.vol += s.rectified_voltage_v;
    ++a.n;
    repeats[hk][s.repeat] = true;
  }
  std::vector<SweepPlane> planes;
  for (const auto& [hk, row] : grid) {
    SweepPlane p;
    p.distal_m = hk * 1e-4;
    p.repeats = static_cast<int>(repeats[hk].size());
    for (const auto& [rk, a] : row) {
      p.lateral_m.push_back(a.lateral / a.n);
      p.input_current_a.push_back(a.cur / a.n);
      p.rectified_voltage_v.push_back(a.vol / a.n);
    }
    planes.push_back(std::move(p));
  }
  return planes;
}

std::vector<double> distal_range(double min_m, double max_m, double step_m) {
  if (!(step_m > 0.0) || !(max_m >= min_m) || !(min_m > 0.0)) {
    throw std::invalid_argument("distal_range: need 0 < min <= max and step > 0");
  }
  std::vector<double> out;
  const int n = static_cast<int>(std::floor((max_m - min_m) / step_m + 1e-9));
  for (int i = 0; i <= n; ++i) out.push_back(min_m + step_m * i);
  return out;
}

std::vector<SweepSample> generate_sweeps(const Plant& plant, const SweepPlan& plan, std::mt19937_64& rng) {
  if (!(plan.lateral_step_m > 0.0) || plan.lateral_max_m < 0.0 || plan.repeats < 1) {
    throw std::invalid_argument("generate_sweeps: need lateral_step_m > 0, lateral_max_m >= 0, repeats >= 1");
  }
  const int n = static_cast<int>(std::floor(plan.lateral_max_m / plan.lateral_step_m + 1e-9));
  // The truth does not change between repeats: compute it once, then draw the noise.
  std::vector<std::vector<PlantTruth>> truth(plan.distal_m.size());
  for (std::size_t k = 0; k < plan.distal_m.size(); ++k) {
    for (int i = 0; i <= n; ++i) {
      truth[k].push_back(plant.truth(RelativePose{plan.lateral_step_m * i, 0.0, plan.distal_m[k], 0.0, 0.0}));
    }
  }
  std::vector<SweepSample> out;
  out.reserve(static_cast<std::size_t>(plan.repeats) * plan.distal_m.size() * (n + 1));
  for (int rep = 0; rep < plan.repeats; ++rep) {
    for (std::size_t k = 0; k < plan.distal_m.size(); ++k) {
      for (int i = 0; i <= n; ++i) {
        const PlantReading m = plant.add_noise(truth[k][i], rng);
        SweepSample s;
        s.distal_m = plan.distal_m[k];
        s.lateral_m = plan.lateral_step_m * i;
        s.input_current_a = m.input_current_a;
        s.rectified_voltage_v = m.rectified_voltage_v;
        s.repeat = rep;
        out.push_back(s);
      }
    }
  }
  return out;
}

}  // namespace ipt::physics
