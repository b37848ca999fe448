// Plain data shared by the filter, the planners and the session.
//
// Frame: the gantry frame of idl/common.idl (origin at a workspace corner, x and y along the axes).
// A particle is a hypothesis for the hidden receiver's centre (x, y) and its distal separation h
// below the transmitter plane.
#pragma once

#include <optional>
#include <vector>

namespace ipt::estimator {

struct Pose2 {
  double x_m{0.0};
  double y_m{0.0};
};

double distance_m(const Pose2& a, const Pose2& b);

// The rectangle the gantry can reach and where the receiver may be: [0, size_x] x [0, size_y].
struct Workspace {
  double size_x_m{0.8};
  double size_y_m{0.8};
  bool contains(double x_m, double y_m) const {
    return x_m >= 0.0 && x_m <= size_x_m && y_m >= 0.0 && y_m <= size_y_m;
  }
  Pose2 clamp(const Pose2& p) const;
  double diagonal_m() const;
};

// How a reading was taken. A settled reading is an average at a pose the gantry has stopped at; an
// on-move sample is one transmitter-current sample taken while travelling, stamped with the pose
// at the instant it was sampled.
enum class ReadingMode { kSettled, kOnMove };

// One observation at one pose. Either signal may be absent (e.g. V_Rout lost on the radio link).
// A sigma of 0 means "use the configured noise for this signal and mode".
struct SignalValues {
  std::optional<double> input_current_a;
  std::optional<double> rectified_voltage_v;
  double current_sigma_a{0.0};
  double voltage_sigma_v{0.0};
};

// The posterior summarised. Field meanings follow AlignmentEstimate in idl/alignment.idl.
struct Estimate {
  Pose2 best;                // highest-weight particle
  double best_h_m{0.0};
  Pose2 mean;                // posterior mean over the whole cloud (misleading when multimodal)
  double mean_h_m{0.0};
  Pose2 mode;                // weighted mean of the particles near the best one (mean shift)
  double mode_h_m{0.0};
  double mode_mass{0.0};     // posterior mass within the mode radius of `mode`
  double spread_m{0.0};      // sqrt(trace(cov_xy) / 2) over the whole cloud
  double mode_spread_m{0.0}; // same, over the particles of the mode only
  double spread_h_m{0.0};    // std of h over the whole cloud
  double effective_sample_size{0.0};
  // Discrete-plane filters: posterior mass per plane, ordered like the planes (empty otherwise).
  std::vector<double> plane_distal_m;
  std::vector<double> plane_mass;
};

// One particle for pictures (ParticleCloud in idl/alignment.idl).
struct CloudPoint {
  float x_m;
  float y_m;
  float h_m;
  float weight;  // normalised over the returned points
};

}  // namespace ipt::estimator
