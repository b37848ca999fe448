// Linear misalignment sweeps (Section 3.1 of the reference paper): data, CSV format, generation.
//
// CSV format (one sample per line, UTF-8, comma separated, '.' decimal point):
//   - lines starting with '#' and blank lines are ignored anywhere;
//   - the first other line is the header and must name these five columns, in any order (extra
//     columns are rejected so a typo cannot hide a column):
//       distal_m             distal separation h between the coil planes, metres (> 0)
//       lateral_m            lateral offset r from peak alignment along the sweep line, metres (>= 0)
//       input_current_a      transmitter DC input current I_in, amperes
//       rectified_voltage_v  receiver rectified voltage V_Rout, volts
//       repeat               0-based index of the repeated sweep this sample belongs to (integer)
//   - every data line has exactly five fields.
// Example:
//   # ipt-model sweep --seed 1 --repeats 5
//   distal_m,lateral_m,input_current_a,rectified_voltage_v,repeat
//   0.16,0.000,0.7712,32.61,0
// Errors name the file, the line and the column: "sweeps.csv:12: column 3 (input_current_a):
// 'abc' is not a number".
#pragma once

#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "ipt/physics/plant.hpp"

namespace ipt::physics {

struct SweepSample {
  double distal_m{0.0};
  double lateral_m{0.0};
  double input_current_a{0.0};
  double rectified_voltage_v{0.0};
  int repeat{0};
};

class SweepFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws SweepFormatError (bad content) or std::runtime_error (cannot open).
std::vector<SweepSample> read_sweep_csv(const std::string& path);
// Parses CSV text; `origin` names it in errors.
std::vector<SweepSample> parse_sweep_csv(const std::string& text, const std::string& origin);
void write_sweep_csv(const std::string& path, const std::vector<SweepSample>& samples,
                     const std::string& comment = "");

// One distal plane, repeats averaged at each lateral offset (as in the paper), sorted by lateral.
struct SweepPlane {
  double distal_m{0.0};
  int repeats{0};
  std::vector<double> lateral_m;
  std::vector<double> input_current_a;
  std::vector<double> rectified_voltage_v;
};

// Groups by distal separation (to 0.1 mm) and lateral offset (to 1 um) and averages; planes are
// returned by increasing distal_m.
std::vector<SweepPlane> average_sweeps(const std::vector<SweepSample>& samples);

struct SweepPlan {
  std::vector<double> distal_m{0.16, 0.18, 0.20, 0.22, 0.24, 0.26, 0.28, 0.30};
  double lateral_max_m{0.30};
  double lateral_step_m{0.001};
  int repeats{5};
};

// The sweep plan of the paper from a range: distal_min..distal_max inclusive in steps.
std::vector<double> distal_range(double min_m, double max_m, double step_m);

// Runs the plan on the plant: the receiver moves along +x under a transmitter at the origin, one
// noisy sample per (repeat, plane, lateral offset), drawn from `rng` in that loop order.
std::vector<SweepSample> generate_sweeps(const Plant& plant, const SweepPlan& plan, std::mt19937_64& rng);

}  // namespace ipt::physics
