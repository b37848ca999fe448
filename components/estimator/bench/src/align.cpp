#include "ipt/estimator/bench/align.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "ipt/model/empirical_model.hpp"

namespace ipt::estimator::bench {

using model::SignalKind;

// ---------------------------------------------------------------------------------------------
// Model

MismatchedModel::MismatchedModel(std::shared_ptr<const model::SignalModel> base, double gain_error,
                                 double distal_error_m)
    : base_(std::move(base)), gain_(1.0 + gain_error), distal_error_m_(distal_error_m) {}

double MismatchedModel::expected(SignalKind kind, double lateral_m, double distal_m) const {
  return gain_ * base_->expected(kind, lateral_m, distal_m + distal_error_m_);
}

void MismatchedModel::valid_distal_range(double& lo_m, double& hi_m) const {
  base_->valid_distal_range(lo_m, hi_m);
  lo_m -= distal_error_m_;
  hi_m -= distal_error_m_;
}

std::string MismatchedModel::name() const {
  std::ostringstream o;
  o << base_->name() << " x" << gain_ << " at h" << (distal_error_m_ >= 0 ? "+" : "")
    << distal_error_m_;
  return o.str();
}

ModelInfo build_filter_model(const Scenario& sc, std::uint64_t seed) {
  const physics::Plant plant(sc.plant);
  Rng rng(derive_seed(seed, 0x5EED5));
  std::vector<physics::SweepSample> sweeps = physics::generate_sweeps(plant, sc.sweeps, rng);
  if (sc.far_field_sweep_m > sc.sweeps.lateral_max_m) {
    // The far tail, on its own noise stream so that the fitted planes stay those of the paper's
    // 0-30 cm sweeps: the model tapers to the floor it measures there instead of holding 30 cm.
    physics::SweepPlan far = sc.sweeps;
    far.lateral_max_m = sc.far_field_sweep_m;
    far.lateral_step_m = 0.005;
    Rng far_rng(derive_seed(seed, 0x5EED6));
    for (const physics::SweepSample& s : physics::generate_sweeps(plant, far, far_rng)) {
      if (s.lateral_m > sc.sweeps.lateral_max_m + 1e-9) sweeps.push_back(s);
    }
  }
  auto fitted = std::make_shared<const model::EmpiricalSignalModel>(
      model::fit_empirical_model(sweeps, model::EmpiricalSignalModel::kDefaultFitLateralMaxM,
                                 "ipt-bench sweeps of scenario " + sc.name));
  ModelInfo info;
  for (const auto& p : fitted->planes()) {
    info.current_rmse_a += p.current_rmse_a / fitted->planes().size();
    info.voltage_rmse_v += p.voltage_rmse_v / fitted->planes().size();
  }
  if (sc.model_gain_error != 0.0 || sc.model_distal_error_m != 0.0) {
    info.model = std::make_shared<const MismatchedModel>(fitted, sc.model_gain_error,
                                                         sc.model_distal_error_m);
  } else {
    info.model = fitted;
  }
  return info;
}

// ---------------------------------------------------------------------------------------------
// Variants

const std::vector<std::string>& known_variants() {
  static const std::vector<std::string> names = {
      "sis2d_i", "sis2d_v", "sis2d_c", "sir2d_i", "sir2d_v", "sir2d_i_kernel", "sir2d_v_kernel",
      "sis3d_i", "sis3d_v",
      "ours", "ours_i", "ours_v", "ours_c", "ours_i_mls", "ours_i_settled", "ours_i_expected", "ours_i_straight"};
  return names;
}

namespace {

// The distal prior of 3D filters: the scenario's range, or distal_m +- uncertainty, inside the
// range the filter's model covers.
void distal_prior(const Scenario& sc, const ModelInfo& info, double& lo, double& hi) {
  double mlo = 0.0, mhi = 0.0;
  info.model->valid_distal_range(mlo, mhi);
  lo = sc.distal_known ? sc.distal_m - sc.distal_uncertainty_m : sc.distal_lo_m;
  hi = sc.distal_known ? sc.distal_m + sc.distal_uncertainty_m : sc.distal_hi_m;
  lo = std::max(lo, mlo);
  hi = std::min(hi, mhi);
  if (!(hi > lo)) {
    throw std::invalid_argument("scenario " + sc.name + ": the h prior leaves the model's range");
  }
}

double hypot2(double a, double b) { return std::sqrt(a * a + b * b); }

}  // namespace

// Our variants stop only with the mode this close to the gantry (see PlannerConfig::stop_mode_m);
// the estimator node's planner.stop_mode_m default is the same figure.
constexpr double kOursStopModeM = 0.0045;

SessionConfig make_variant(const std::string& name, const Scenario& sc, const ModelInfo& info) {
  SessionConfig c;
  c.filter.workspace = sc.workspace;
  c.filter.particles = sc.particles;
  c.gantry_speed_m_s = sc.sim.speed_m_s;
  c.on_move_rate_hz = sc.sim.sample_rate_hz;
  c.lateral_max_m = std::min(0.6, sc.workspace.diagonal_m());
  // The noise the filters assume: the sensor noise of what they read, plus the model's own fit
  // error (an empirical model is never exact).
  const double n = std::max(1, sc.sim.settled_samples);
  c.current_sigma_a = hypot2(sc.sim.current_noise_a / std::sqrt(n), info.current_rmse_a);
  c.voltage_sigma_v = hypot2(sc.sim.voltage_noise_v / std::sqrt(n), info.voltage_rmse_v);
  c.on_move_current_sigma_a = hypot2(sc.sim.current_noise_a, info.current_rmse_a);
  double mlo = 0.0, mhi = 0.0;
  info.model->valid_distal_range(mlo, mhi);
  c.filter.distal_m = std::clamp(sc.distal_m, mlo, mhi);

  auto signal_of = [&](char s) {
    return s == 'i' ? SignalUse::kCurrent : s == 'v' ? SignalUse::kVoltage : SignalUse::kCombined;
  };
  const bool paper = name.rfind("sis", 0) == 0 || name.rfind("sir", 0) == 0;
  if (paper) {
    // sir2d_i_kernel, sir2d_v_kernel: the SIR with a kernel around each resampled copy.
    const std::string kSuffix = "_kernel";
    const bool kernel = name.size() == 7 + kSuffix.size() && name.compare(0, 3, "sir") == 0 &&
                        name.compare(7, kSuffix.size(), kSuffix) == 0;
    if ((name.size() != 7 && !kernel) || name[5] != '_' || (name[6] != 'i' && name[6] != 'v' && name[6] != 'c')) {
      throw std::invalid_argument("unknown variant '" + name + "'");
    }
    c.signal = signal_of(name[6]);
    c.planner.kind = "mls";
    c.filter.likelihood = LikelihoodKind::kGaussian;
    c.filter.init = InitLayout::kUniform;
    c.fuse_on_move = false;
    if (name.compare(0, 3, "sir") == 0) {
      c.filter.resampling = ResamplingPolicy::kOnceAboveThreshold;
      c.filter.scheme = ResamplingScheme::kMultinomial;
      c.filter.threshold_fraction = 0.02;
      if (kernel) {
        // Section 2.2.2: resampling "produces a dense field of particles in areas where the hidden
        // coil is most probably located". Copies of a few parents are not a field: each copy is
        // drawn around its parent with a Gaussian kernel of half the prior's particle spacing
        // (9.2 mm for 1875 particles on 80 x 80 cm). Still one multinomial resampling, once.
        c.filter.move = MoveStep::kJitter;
        c.filter.jitter_factor = 1e-9;  // no spread-relative part: the kernel alone
        c.filter.min_move_scale_m =
            0.5 * std::sqrt(sc.workspace.size_x_m * sc.workspace.size_y_m / std::max(1, c.filter.particles));
      }
    } else {
      c.filter.resampling = ResamplingPolicy::kNever;
    }
    if (name.compare(3, 2, "3d") == 0) {
      c.filter.distal_mode = DistalMode::kPlanes;
      distal_prior(sc, info, c.filter.distal_lo_m, c.filter.distal_hi_m);
      c.filter.distal_planes = 5;
      // Section 2.2.3: keeping the 2D spread in a full 3D cloud would take N^(3/2) particles, so
      // the particles go on discrete h planes instead; each plane keeps the 2D filter's spread.
      c.filter.particles = sc.particles * c.filter.distal_planes;
    } else if (name.compare(3, 2, "2d") == 0) {
      c.filter.distal_mode = DistalMode::kFixed;
    } else {
      throw std::invalid_argument("unknown variant '" + name + "'");
    }
    return c;
  }

  static const std::map<std::string, int> ours = {
      {"ours", 0}, {"ours_i", 1}, {"ours_v", 2}, {"ours_c", 3},
      {"ours_i_mls", 4}, {"ours_i_settled", 5}, {"ours_i_expected", 6}, {"ours_i_straight", 7}};
  const auto it = ours.find(name);
  if (it == ours.end()) {
    std::string all;
    for (const auto& v : known_variants()) all += (all.empty() ? "" : ", ") + v;
    throw std::invalid_argument("unknown variant '" + name + "': expected one of " + all);
  }
  c.signal = it->second == 0 ? sc.signal
             : it->second == 2 ? SignalUse::kVoltage
             : it->second == 3 ? SignalUse::kCombined
                               : SignalUse::kCurrent;
  c.filter.init = InitLayout::kLowDiscrepancy;
  c.filter.likelihood = LikelihoodKind::kGaussian;
  c.filter.gain_prior_sigma = 0.1;
  c.filter.resampling = ResamplingPolicy::kEss;
  c.filter.scheme = ResamplingScheme::kSystematic;
  c.filter.move = MoveStep::kMetropolis;
  c.filter.distal_mode = DistalMode::kContinuous;
  distal_prior(sc, info, c.filter.distal_lo_m, c.filter.distal_hi_m);
  c.fuse_on_move = it->second != 5;
  c.planner.kind = it->second == 4 ? "mls" : it->second == 6 ? "expected_moves" : "entropy";
  // Entropy is in nats: 3 per metre keeps paths short without giving up a move's worth of
  // information. The planner counts the mirror ambiguity of a straight move (without it, it
  // believes a sweep through the middle of a broad belief resolves it, and plans the next move
  // from that) and prices half the expected distance left from a candidate to the receiver (the
  // next move travels it). A bonus of 2 nats for the chance of ending aligned makes it end its
  // moves on a probable mode rather than beside it. A 9 mm stop radius (90 % of the mass) saves
  // the final refinements that gain a few millimetres and keeps p99 under 1 cm. All tuned on
  // nominal, seed 1, 300-2000 trials, checked on unknown_h, gain_error and distal_error; see
  // docs/results/alignment.md.
  if (it->second == 6) {
    c.planner.path_cost_per_m = 0.5;
  } else {
    c.planner.path_cost_per_m = 3.0;
    c.planner.mirror_aware = true;
    c.planner.remaining_path_weight = 0.5;
    c.planner.align_bonus = 2.0;
    c.planner.stop_radius_m = 0.009;
    c.planner.stop_mode_m = kOursStopModeM;
  }
  // Bent moves (one command through a via point) break the mirror ambiguity of a straight sweep;
  // they need readings along the legs, so the planner only plans them when the current is sampled
  // on the move (not for ours_v). ours_i_straight is ours_i without them.
  if (c.planner.kind == "entropy" && it->second != 7) c.planner.via_candidates = 6;
  return c;
}

// ---------------------------------------------------------------------------------------------
// Trials

namespace {

class PlantWorld final : public sim::World {
 public:
  PlantWorld(const physics::Plant& plant, const physics::ReceiverPose& rx, double peak)
      : plant_(plant), rx_(rx), peak_(peak) {}
  sim::Signals truth(const Pose2& g) const override {
    const physics::PlantTruth t = plant_.truth(physics::TransmitterPose{g.x_m, g.y_m, 0.0}, rx_);
    return {t.input_current_a, t.rectified_voltage_v};
  }
  double efficiency(const Pose2& g) const override {
    return plant_.efficiency(physics::TransmitterPose{g.x_m, g.y_m, 0.0}, rx_);
  }
  double peak_efficiency() const override { return peak_; }

 private:
  const physics::Plant& plant_;
  physics::ReceiverPose rx_;
  double peak_;
};

struct Geometry {
  Pose2 start;
  Pose2 receiver;
  double distal_m;
  double yaw_rad;
};

Geometry draw_geometry(const Scenario& sc, std::uint64_t seed, int trial) {
  Rng g(derive_seed(seed, static_cast<std::uint64_t>(trial) * 4 + 0));
  Geometry geo;
  geo.receiver = {0.5 * sc.workspace.size_x_m + sc.receiver_region_x_m * (uniform01(g) - 0.5),
                  0.5 * sc.workspace.size_y_m + sc.receiver_region_y_m * (uniform01(g) - 0.5)};
  geo.start = {sc.workspace.size_x_m * uniform01(g), sc.workspace.size_y_m * uniform01(g)};
  geo.distal_m = sc.distal_known ? sc.distal_m : uniform(g, sc.distal_lo_m, sc.distal_hi_m);
  geo.yaw_rad = sc.receiver_yaw_random ? uniform(g, 0.0, M_PI / 2.0) : 0.0;
  return geo;
}

// Peak efficiency per h is expensive (a search); cache it on a 1 mm grid of h.
class PeakCache {
 public:
  explicit PeakCache(const physics::Plant& plant) : plant_(plant) {}
  double at(double distal_m) {
    const long key = std::lround(distal_m * 1e4);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
    const double v = plant_.peak_efficiency(distal_m);
    cache_.emplace(key, v);
    return v;
  }

 private:
  const physics::Plant& plant_;
  std::map<long, double> cache_;
};

struct Runner {
  const Scenario& sc;
  physics::Plant plant;
  PeakCache peaks;
  explicit Runner(const Scenario& s) : sc(s), plant(s.plant), peaks(plant) {}

  sim::TrialResult run(const SessionConfig& config, AlignmentSession& session, std::uint64_t seed,
                       int trial, std::vector<sim::TraceStep>* trace = nullptr) {
    const Geometry geo = draw_geometry(sc, seed, trial);
    physics::ReceiverPose rx;
    rx.x_m = geo.receiver.x_m;
    rx.y_m = geo.receiver.y_m;
    rx.z_m = -geo.distal_m;
    rx.yaw_rad = geo.yaw_rad;
    const PlantWorld world(plant, rx, peaks.at(geo.distal_m));
    sim::TrialSetup setup;
    setup.start = geo.start;
    setup.receiver = geo.receiver;
    setup.receiver_distal_m = geo.distal_m;
    setup.seed = derive_seed(seed, static_cast<std::uint64_t>(trial) * 4 + 1);
    Rng noise(derive_seed(seed, static_cast<std::uint64_t>(trial) * 4 + 2));
    return sim::run_trial(session, config, world, setup, sc.sim, noise, trace);
  }
};

void print_trace(const std::string& variant, int trial, const Geometry& geo,
                 const std::vector<sim::TraceStep>& trace, const sim::TrialResult& r) {
  std::fprintf(stderr, "trace %s trial %d: receiver (%.4f, %.4f) h %.4f, start (%.4f, %.4f), %.3f m away\n",
               variant.c_str(), trial, geo.receiver.x_m, geo.receiver.y_m, geo.distal_m,
               geo.start.x_m, geo.start.y_m, r.straight_m);
  for (const sim::TraceStep& s : trace) {
    std::fprintf(stderr,
                 "  at (%.4f, %.4f): mode (%.4f, %.4f) h %.4f mass %.2f spread %.4f ess %.0f -> %s "
                 "(%.4f, %.4f) E[moves] %.2f\n",
                 s.pose.x_m, s.pose.y_m, s.estimate.mode.x_m, s.estimate.mode.y_m,
                 s.estimate.mode_h_m, s.estimate.mode_mass, s.estimate.spread_m,
                 s.estimate.effective_sample_size, s.decision.reason, s.decision.target.x_m,
                 s.decision.target.y_m, s.decision.expected_moves);
    if (s.decision.has_via) {
      std::fprintf(stderr, "    through (%.4f, %.4f)\n", s.decision.via.x_m, s.decision.via.y_m);
    }
  }
  std::fprintf(stderr, "  -> %s after %d moves, error %.4f m, path %.3f m\n",
               r.aligned ? "aligned" : "not aligned", r.moves, r.error_m, r.path_m);
}

struct TracedRun {
  std::string label;
  std::vector<sim::TraceStep> trace;
  sim::TrialResult result;
};

// --trace-svg: one trial, every variant's path over the workspace, y up.
void write_trace_svg(const std::string& path, const Scenario& sc, std::uint64_t seed, int trial,
                     const Geometry& geo, const std::vector<TracedRun>& runs) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("--trace-svg: cannot write " + path);
  const double margin = 40, size = 480;
  const double sx = size / sc.workspace.size_x_m, sy = size / sc.workspace.size_y_m;
  auto X = [&](double x) { return margin + x * sx; };
  auto Y = [&](double y) { return margin + size - y * sy; };
  static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#17becf"};
  char buf[512];
  f << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << size + 2 * margin + 220 << "\" height=\""
    << size + 2 * margin << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  f << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  std::snprintf(buf, sizeof buf,
                "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" stroke=\"#444\"/>\n",
                margin, margin, size, size);
  f << buf;
  for (double g = 0.1; g < sc.workspace.size_x_m - 1e-9; g += 0.1) {
    std::snprintf(buf, sizeof buf, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#eee\"/>\n", X(g),
                  Y(0), X(g), Y(sc.workspace.size_y_m));
    f << buf;
  }
  for (double g = 0.1; g < sc.workspace.size_y_m - 1e-9; g += 0.1) {
    std::snprintf(buf, sizeof buf, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#eee\"/>\n", X(0),
                  Y(g), X(sc.workspace.size_x_m), Y(g));
    f << buf;
  }
  // The receiver's coupling range (0.30 m) and the receiver itself.
  std::snprintf(buf, sizeof buf,
                "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"none\" stroke=\"#f4b6b6\" stroke-dasharray=\"4 3\"/>\n"
                "<path d=\"M%.1f %.1f l10 10 m0 -10 l-10 10\" stroke=\"#c00\" stroke-width=\"2\"/>\n",
                X(geo.receiver.x_m), Y(geo.receiver.y_m), sim::kCouplingRangeM * sx, X(geo.receiver.x_m) - 5,
                Y(geo.receiver.y_m) - 5);
  f << buf;
  std::snprintf(buf, sizeof buf, "<rect x=\"%.1f\" y=\"%.1f\" width=\"8\" height=\"8\" fill=\"black\"/>\n",
                X(geo.start.x_m) - 4, Y(geo.start.y_m) - 4);
  f << buf;
  double legend_y = margin + 10;
  for (std::size_t v = 0; v < runs.size(); ++v) {
    const char* c = colours[v % 6];
    const TracedRun& run = runs[v];
    std::string pts;
    std::string marks;
    Pose2 at = geo.start;
    auto add = [&](const Pose2& p) {
      std::snprintf(buf, sizeof buf, "%.1f,%.1f ", X(p.x_m), Y(p.y_m));
      pts += buf;
    };
    add(at);
    for (const sim::TraceStep& s : run.trace) {
      if (s.decision.kind != PlanDecision::Kind::kMove) break;
      if (s.decision.has_via) {
        add(s.decision.via);
        std::snprintf(buf, sizeof buf,
                      "<rect x=\"%.1f\" y=\"%.1f\" width=\"7\" height=\"7\" fill=\"white\" stroke=\"%s\" "
                      "transform=\"rotate(45 %.1f %.1f)\"/>\n",
                      X(s.decision.via.x_m) - 3.5, Y(s.decision.via.y_m) - 3.5, c, X(s.decision.via.x_m),
                      Y(s.decision.via.y_m));
        marks += buf;
      }
      add(s.decision.target);
      std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3.5\" fill=\"%s\"/>\n",
                    X(s.decision.target.x_m), Y(s.decision.target.y_m), c);
      marks += buf;
      at = s.decision.target;
    }
    f << "<polyline points=\"" << pts << "\" fill=\"none\" stroke=\"" << c
      << "\" stroke-width=\"1.8\" stroke-opacity=\"0.85\"/>\n"
      << marks;
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"3\"/>"
                  "<text x=\"%.1f\" y=\"%.1f\">%s</text>"
                  "<text x=\"%.1f\" y=\"%.1f\" fill=\"#555\">%d moves, path %.0f mm, %.1f mm off</text>\n",
                  2 * margin + size - 20, legend_y, 2 * margin + size, legend_y, c, 2 * margin + size + 6,
                  legend_y + 4, run.label.c_str(), 2 * margin + size - 20, legend_y + 20, run.result.moves,
                  run.result.path_m * 1000, run.result.error_m * 1000);
    f << buf;
    legend_y += 44;
  }
  std::snprintf(buf, sizeof buf,
                "<text x=\"%.1f\" y=\"%.1f\" fill=\"#555\">scenario %s, seed %llu, trial %d</text>\n"
                "<text x=\"%.1f\" y=\"%.1f\" fill=\"#555\">black square: start; red cross: hidden "
                "receiver (dashed: 30 cm)</text>\n"
                "<text x=\"%.1f\" y=\"%.1f\" fill=\"#555\">dots: settled readings; diamonds: via "
                "points; grid 10 cm</text>\n",
                margin, 20.0, sc.name.c_str(), static_cast<unsigned long long>(seed), trial, margin,
                size + margin + 22, margin, size + margin + 36);
  f << buf << "</svg>\n";
}

// One CSV row of --per-trial: the trial's figures, its geometry, every decision with the length
// of the move it commanded (mm), and the posterior mode before each decision as
// mass/spread_mm/error_mm (error: mode to receiver).
void write_trial_row(std::FILE* csv, const std::string& variant, int trial, const Geometry& geo,
                     const std::vector<sim::TraceStep>& trace, const sim::TrialResult& r) {
  std::string decisions, modes;
  char buf[96];
  for (const sim::TraceStep& s : trace) {
    if (!decisions.empty()) {
      decisions += ' ';
      modes += ' ';
    }
    decisions += s.decision.reason;
    if (s.decision.kind == PlanDecision::Kind::kMove) {
      const double len = s.decision.has_via ? distance_m(s.pose, s.decision.via) + distance_m(s.decision.via, s.decision.target)
                                            : distance_m(s.pose, s.decision.target);
      std::snprintf(buf, sizeof buf, ":%.0f", 1000.0 * len);
      decisions += buf;
    }
    std::snprintf(buf, sizeof buf, "%.2f/%.1f/%.1f", s.estimate.mode_mass,
                  1000.0 * s.estimate.mode_spread_m,
                  1000.0 * distance_m(s.estimate.mode, geo.receiver));
    modes += buf;
  }
  std::fprintf(csv, "%s,%d,%d,%.4f,%d,%.4f,%.5f,%d,%.5f,%.4f,%.4f,%.4f,%.4f,%s,%s\n",
               variant.c_str(), trial, r.initially_coupled ? 1 : 0, r.straight_m, r.moves,
               r.path_m, r.error_m, r.aligned ? 1 : 0, r.h_error_m, geo.start.x_m, geo.start.y_m,
               geo.receiver.x_m, geo.receiver.y_m, decisions.c_str(), modes.c_str());
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  // Nearest rank.
  const auto rank = static_cast<std::size_t>(std::ceil(p * v.size()));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

}  // namespace

sim::TrialResult run_one(const Scenario& scenario, const ModelInfo& info,
                         const SessionConfig& config, AlignmentSession& session,
                         std::uint64_t seed, int trial, std::vector<sim::TraceStep>* trace) {
  (void)info;
  Runner runner(scenario);
  return runner.run(config, session, seed, trial, trace);
}

std::vector<VariantStats> run_align(const Scenario& sc, const AlignOptions& opt) {
  const ModelInfo info = build_filter_model(sc, opt.seed);
  Runner runner(sc);
  std::vector<VariantStats> out;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> csv_file(nullptr, &std::fclose);
  if (!opt.per_trial_csv.empty()) {
    csv_file.reset(std::fopen(opt.per_trial_csv.c_str(), "w"));
    if (!csv_file) throw std::runtime_error("--per-trial: cannot write " + opt.per_trial_csv);
  }
  std::FILE* csv = csv_file.get();
  if (csv) {
    std::fprintf(csv, "variant,trial,coupled,straight_m,moves,path_m,error_m,aligned,h_error_m,"
                      "start_x_m,start_y_m,receiver_x_m,receiver_y_m,decisions,modes\n");
  }
  if (!opt.trace_svg.empty() && opt.trace_trial < 0) {
    throw std::invalid_argument("--trace-svg needs --trace N (the trial to draw)");
  }
  std::vector<TracedRun> traced;
  for (const std::string& name : opt.variants) {
    SessionConfig config = make_variant(name, sc, info);
    std::string label = name;
    if (config.planner.kind != "mls") {  // entropy and expected_moves price travel
      char buf[64];
      if (opt.path_cost_per_m) {
        config.planner.path_cost_per_m = *opt.path_cost_per_m;
        std::snprintf(buf, sizeof buf, "%spc=%g", label == name ? "[" : ",", *opt.path_cost_per_m);
        label += buf;
      }
      if (opt.remaining_path_weight) {
        config.planner.remaining_path_weight = *opt.remaining_path_weight;
        std::snprintf(buf, sizeof buf, "%srw=%g", label == name ? "[" : ",", *opt.remaining_path_weight);
        label += buf;
      }
      if (opt.stop_mode_m) {
        config.planner.stop_mode_m = *opt.stop_mode_m;
        std::snprintf(buf, sizeof buf, "%ssm=%g", label == name ? "[" : ",", *opt.stop_mode_m);
        label += buf;
      }
      if (label != name) label += "]";
      validate(config.planner);
    }
    AlignmentSession session(info.model);
    VariantStats st;
    st.name = label;
    std::vector<double> moves, errors, h_errors, coupled_moves, eff;
    double readings = 0, ratio = 0, path_ratio = 0, time_s = 0, bent = 0;
    const auto t0 = std::chrono::steady_clock::now();
    auto last = t0;
    for (int k = 0; k < opt.trials; ++k) {
      std::vector<sim::TraceStep> trace;
      const bool tracing = k == opt.trace_trial;
      const sim::TrialResult r =
          runner.run(config, session, opt.seed, k, tracing || csv ? &trace : nullptr);
      if (tracing) print_trace(name, k, draw_geometry(sc, opt.seed, k), trace, r);
      if (tracing && !opt.trace_svg.empty()) traced.push_back({label, trace, r});
      if (csv) write_trial_row(csv, name, k, draw_geometry(sc, opt.seed, k), trace, r);
      ++st.trials;
      (r.initially_coupled ? st.initially_coupled : st.initially_uncoupled) += 1;
      moves.push_back(r.moves);
      if (r.initially_coupled) coupled_moves.push_back(r.moves);
      errors.push_back(r.error_m);
      h_errors.push_back(r.h_error_m);
      eff.push_back(r.efficiency);
      readings += r.readings;
      bent += r.bent_moves;
      ratio += r.efficiency_ratio;
      // Against at least 1 cm: a start right above the receiver would divide by ~0.
      path_ratio += r.path_m / std::max(r.straight_m, 0.01);
      time_s += r.time_s;
      if (!r.aligned || r.error_m > kFailureErrorM) ++st.failures;
      const auto now = std::chrono::steady_clock::now();
      if (opt.progress && (now - last > std::chrono::seconds(2) || k + 1 == opt.trials)) {
        opt.progress(name, k + 1, opt.trials);
        last = now;
      }
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double n = std::max(1, st.trials);
    auto mean = [](const std::vector<double>& v) {
      double s = 0;
      for (double x : v) s += x;
      return v.empty() ? 0.0 : s / v.size();
    };
    st.moves_mean = mean(moves);
    st.moves_p95 = percentile(moves, 0.95);
    st.moves_mean_coupled = mean(coupled_moves);
    double var = 0;
    for (double m : coupled_moves) var += (m - st.moves_mean_coupled) * (m - st.moves_mean_coupled);
    st.moves_std_coupled = coupled_moves.size() > 1 ? std::sqrt(var / (coupled_moves.size() - 1)) : 0;
    st.readings_mean = readings / n;
    st.error_mean_m = mean(errors);
    st.error_median_m = percentile(errors, 0.5);
    st.error_p99_m = percentile(errors, 0.99);
    st.efficiency_mean = mean(eff);
    var = 0;
    for (double e : eff) var += (e - st.efficiency_mean) * (e - st.efficiency_mean);
    st.efficiency_std = eff.size() > 1 ? std::sqrt(var / (eff.size() - 1)) : 0;
    st.efficiency_ratio_mean = ratio / n;
    st.path_ratio_mean = path_ratio / n;
    st.bent_moves_mean = bent / n;
    st.time_s_mean = time_s / n;
    st.h_error_mean_m = mean(h_errors);
    st.h_error_median_m = percentile(h_errors, 0.5);
    st.wall_s_per_trial = wall / n;
    out.push_back(st);
  }
  if (!opt.trace_svg.empty() && opt.trace_trial < opt.trials) {
    write_trace_svg(opt.trace_svg, sc, opt.seed, opt.trace_trial, draw_geometry(sc, opt.seed, opt.trace_trial), traced);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Output

std::string format_table(const Scenario& sc, std::uint64_t seed, const std::vector<VariantStats>& v) {
  std::ostringstream o;
  o << "scenario " << sc.name << "  seed " << seed << "  h "
    << (sc.distal_known ? std::to_string(sc.distal_m * 100).substr(0, 5) + " cm"
                        : "unknown in [" + std::to_string(sc.distal_lo_m * 100).substr(0, 4) + ", " +
                              std::to_string(sc.distal_hi_m * 100).substr(0, 4) + "] cm")
    << "\n";
  o << std::left << std::setw(16) << "filter" << std::right << std::setw(9) << "IU,IC"
    << std::setw(10) << "err mean" << std::setw(9) << "err med" << std::setw(9) << "err p99"
    << std::setw(8) << "eta" << std::setw(8) << "sd eta" << std::setw(8) << "ratio"
    << std::setw(8) << "IC mv" << std::setw(8) << "sd IC" << std::setw(8) << "moves"
    << std::setw(6) << "p95" << std::setw(6) << "bent" << std::setw(8) << "reads" << std::setw(7) << "path"
    << std::setw(8) << "time s" << std::setw(8) << "h err" << std::setw(6) << "fail"
    << std::setw(9) << "ms/trial" << "\n";
  o << std::fixed;
  for (const VariantStats& s : v) {
    std::ostringstream split;
    split << s.initially_uncoupled << "," << s.initially_coupled;
    o << std::left << std::setw(16) << s.name << std::right << std::setw(9) << split.str()
      << std::setprecision(2) << std::setw(7) << s.error_mean_m * 100 << " cm" << std::setw(6)
      << s.error_median_m * 1000 << " mm" << std::setprecision(1) << std::setw(6)
      << s.error_p99_m * 1000 << " mm" << std::setprecision(1) << std::setw(7)
      << s.efficiency_mean * 100 << "%" << std::setprecision(2) << std::setw(7)
      << s.efficiency_std * 100 << "%" << std::setprecision(4) << std::setw(8)
      << s.efficiency_ratio_mean << std::setprecision(2) << std::setw(8) << s.moves_mean_coupled
      << std::setw(8) << s.moves_std_coupled << std::setw(8) << s.moves_mean << std::setprecision(0)
      << std::setw(6) << s.moves_p95 << std::setprecision(2) << std::setw(6) << s.bent_moves_mean
      << std::setw(8) << s.readings_mean
      << std::setw(7) << s.path_ratio_mean << std::setprecision(1) << std::setw(8) << s.time_s_mean
      << std::setprecision(1) << std::setw(5) << s.h_error_mean_m * 1000 << "mm" << std::setw(5)
      << s.failures << std::setprecision(1) << std::setw(9) << s.wall_s_per_trial * 1000 << "\n";
  }
  o << "err: final lateral distance to the receiver; eta: achieved efficiency (ratio: over the peak "
       "at that h); IC mv: moves of initially coupled trials (the paper's 'Avg. Speed'); moves: "
       "all trials; bent: moves through a via point per trial; path: travelled / straight line; h err: |estimated - true| distal "
       "separation; fail: not aligned within 30 moves or > 3 cm off\n";
  return o.str();
}

std::string format_json(const Scenario& sc, std::uint64_t seed, const std::vector<VariantStats>& v) {
  nlohmann::ordered_json j;
  j["scenario"] = sc.name;
  j["seed"] = seed;
  j["variants"] = nlohmann::ordered_json::array();
  for (const VariantStats& s : v) {
    nlohmann::ordered_json e;
    e["name"] = s.name;
    e["trials"] = s.trials;
    e["initially_uncoupled"] = s.initially_uncoupled;
    e["initially_coupled"] = s.initially_coupled;
    e["moves_mean"] = s.moves_mean;
    e["moves_p95"] = s.moves_p95;
    e["moves_mean_coupled"] = s.moves_mean_coupled;
    e["readings_mean"] = s.readings_mean;
    e["error_mean_m"] = s.error_mean_m;
    e["error_median_m"] = s.error_median_m;
    e["error_p99_m"] = s.error_p99_m;
    e["efficiency_mean"] = s.efficiency_mean;
    e["efficiency_ratio_mean"] = s.efficiency_ratio_mean;
    e["path_ratio_mean"] = s.path_ratio_mean;
    e["bent_moves_mean"] = s.bent_moves_mean;
    e["time_s_mean"] = s.time_s_mean;
    e["failures"] = s.failures;
    j["variants"].push_back(e);
  }
  return j.dump(2) + "\n";
}

}  // namespace ipt::estimator::bench
