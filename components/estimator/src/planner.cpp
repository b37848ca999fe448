#include "ipt/estimator/planner.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace ipt::estimator {

using model::SignalKind;

namespace {

template <class T>
[[noreturn]] void reject(const std::string& field, T value, const std::string& expected) {
  std::ostringstream msg;
  msg << "planner config: " << field << " = " << value << ", expected " << expected;
  throw std::invalid_argument(msg.str());
}

}  // namespace

void validate(const PlannerConfig& c) {
  if (c.kind != "mls" && c.kind != "expected_moves" && c.kind != "entropy") {
    reject("kind", c.kind, "mls, expected_moves or entropy");
  }
  if (!(c.mls_stop_m > 0.0)) reject("mls_stop_m", c.mls_stop_m, "> 0 m");
  if (!(c.stop_radius_m > 0.0)) reject("stop_radius_m", c.stop_radius_m, "> 0 m");
  if (!(c.stop_mass > 0.0 && c.stop_mass <= 1.0)) reject("stop_mass", c.stop_mass, "in (0, 1]");
  if (!(c.stop_mode_m >= 0.0)) reject("stop_mode_m", c.stop_mode_m, ">= 0 m");
  if (c.subsample < 4 || c.subsample > 1024) reject("subsample", c.subsample, "4..1024");
  if (c.grid < 0 || c.grid > 64) reject("grid", c.grid, "0..64");
  if (c.candidate_particles < 0 || c.candidate_particles > 1024) {
    reject("candidate_particles", c.candidate_particles, "0..1024");
  }
  if (!(c.success_radius_m > 0.0)) reject("success_radius_m", c.success_radius_m, "> 0 m");
  if (!(c.path_cost_per_m >= 0.0)) reject("path_cost_per_m", c.path_cost_per_m, ">= 0");
  if (!(c.path_point_spacing_m > 0.0)) {
    reject("path_point_spacing_m", c.path_point_spacing_m, "> 0 m");
  }
  if (!(c.exploit_mass >= 0.0 && c.exploit_mass <= 1.0)) {
    reject("exploit_mass", c.exploit_mass, "in [0, 1]");
  }
  if (!(c.align_bonus >= 0.0)) reject("align_bonus", c.align_bonus, ">= 0");
  if (!(c.remaining_path_weight >= 0.0)) {
    reject("remaining_path_weight", c.remaining_path_weight, ">= 0");
  }
  if (c.via_candidates < 0 || c.via_candidates > 64) reject("via_candidates", c.via_candidates, "0..64");
  for (double o : c.via_offsets) {
    if (!(o > 0.0 && o <= 2.0)) reject("via_offsets", o, "each in (0, 2]");
  }
  if (!(c.info_temper > 0.0 && c.info_temper <= 1.0)) {
    reject("info_temper", c.info_temper, "in (0, 1]");
  }
}

bool posterior_concentrated(const ParticleFilter& filter, const Estimate& estimate,
                            const PlannerConfig& config) {
  return filter.mass_within(estimate.mode, config.stop_radius_m) >= config.stop_mass;
}

namespace {

class MlsPlanner final : public Planner {
 public:
  explicit MlsPlanner(const PlannerConfig& c) : config_(c) {}
  PlanDecision plan(const ParticleFilter&, const Estimate& estimate, const Pose2& current,
                    const SensingPlan&, Rng&) override {
    PlanDecision d;
    d.target = estimate.best;
    if (distance_m(estimate.best, current) < config_.mls_stop_m) {
      d.kind = PlanDecision::Kind::kAligned;
      d.target = current;
      d.reason = "converged";
    } else {
      d.reason = "mls";
    }
    return d;
  }
  const char* name() const override { return "mls"; }

 private:
  PlannerConfig config_;
};

// A weighted posterior subsample: the hypotheses the planner reasons about.
struct Hypotheses {
  std::vector<std::size_t> index;  // particle index in the filter
  std::vector<double> weight;      // sums to 1
  std::vector<Pose2> pos;
};

Hypotheses subsample(const ParticleFilter& f, int m, Rng& rng) {
  Hypotheses hs;
  std::vector<std::uint32_t> idx;
  resample_indices(ResamplingScheme::kSystematic, f.weights().data(), f.size(),
                   static_cast<std::size_t>(m), rng, idx);
  const double unit = 1.0 / m;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    if (k > 0 && idx[k] == idx[k - 1]) {
      hs.weight.back() += unit;
      continue;
    }
    hs.index.push_back(idx[k]);
    hs.weight.push_back(unit);
    hs.pos.push_back({f.x(idx[k]), f.y(idx[k])});
  }
  return hs;
}

class InfoPlanner final : public Planner {
 public:
  InfoPlanner(const PlannerConfig& c, bool entropy) : config_(c), entropy_(entropy) {}

  PlanDecision plan(const ParticleFilter& f, const Estimate& est, const Pose2& current,
                    const SensingPlan& sensing, Rng& rng) override {
    PlanDecision d;
    if (f.mass_within(current, config_.stop_radius_m) >= config_.stop_mass &&
        (config_.stop_mode_m <= 0.0 || distance_m(est.mode, current) <= config_.stop_mode_m)) {
      d.kind = PlanDecision::Kind::kAligned;
      d.target = current;
      d.reason = "converged";
      return d;
    }
    if (posterior_concentrated(f, est, config_)) {
      {
        d.target = f.config().workspace.clamp(est.mode);
        d.reason = "refine";
        d.expected_moves = 1.0;
      }
      return d;
    }
    if (config_.exploit_mass > 0.0 && est.mode_mass >= config_.exploit_mass &&
        distance_m(est.mode, current) > config_.success_radius_m) {
      // One mode holds most of the belief: going there is itself informative (its approach
      // samples), and ends aligned when the mode is right.
      d.target = f.config().workspace.clamp(est.mode);
      d.reason = "exploit";
      d.expected_moves = 1.0 + (1.0 - est.mode_mass);
      return d;
    }
    const Hypotheses hs = subsample(f, config_.subsample, rng);
    std::vector<Pose2> candidates = make_candidates(f, est, hs);
    double best_score = 1e300;
    Pose2 best = est.mode;
    double best_moves = 0.0;
    bandwidth_m_ = kde_bandwidth(hs, est);
    prior_xy_m_ = 2.0 * est.spread_m / std::sqrt(static_cast<double>(hs.pos.size()));
    prior_h_m_ = est.spread_h_m;
    std::vector<std::pair<double, Pose2>> scored;
    for (const Pose2& c : candidates) {
      // A move must move: a reading where the last one was taken adds nothing.
      if (distance_m(c, current) < config_.success_radius_m) continue;
      double moves = 0.0;
      const double score = evaluate(f, hs, current, nullptr, c, sensing, moves);
      scored.push_back({score, c});
      if (score < best_score) {
        best_score = score;
        best = c;
        best_moves = moves;
      }
    }
    d.target = best;
    d.reason = "explore";
    d.expected_moves = best_moves;
    // Bent moves pay only with readings along the legs (a settled reading at the target alone
    // cannot tell a leg's mirror images apart).
    if (entropy_ && config_.via_candidates > 0 && sensing.current_on_move && !scored.empty()) {
      const std::size_t n = std::min(scored.size(), static_cast<std::size_t>(config_.via_candidates));
      std::partial_sort(scored.begin(), scored.begin() + static_cast<std::ptrdiff_t>(n), scored.end(),
                        [](const auto& a, const auto& b) { return a.first < b.first; });
      const Workspace& ws = f.config().workspace;
      // Via points keep clear of the workspace edge (the actuator's soft limits, the homing
      // switches), and a via point the edge pushed back onto the straight line is no bend.
      constexpr double kViaMarginM = 0.01;
      auto inset = [&](Pose2 p) {
        p.x_m = std::clamp(p.x_m, kViaMarginM, ws.size_x_m - kViaMarginM);
        p.y_m = std::clamp(p.y_m, kViaMarginM, ws.size_y_m - kViaMarginM);
        return p;
      };
      for (std::size_t k = 0; k < n; ++k) {
        const Pose2 t = scored[k].second;
        const double len = distance_m(current, t);
        const double nx = -(t.y_m - current.y_m) / len, ny = (t.x_m - current.x_m) / len;
        const Pose2 mid{0.5 * (current.x_m + t.x_m), 0.5 * (current.y_m + t.y_m)};
        for (double o : config_.via_offsets) {
          for (double side : {-1.0, 1.0}) {
            const Pose2 v = inset({mid.x_m + side * o * len * nx, mid.y_m + side * o * len * ny});
            const double sideways = std::abs((v.x_m - mid.x_m) * nx + (v.y_m - mid.y_m) * ny);
            if (sideways < 0.1 * len || distance_m(v, current) < config_.success_radius_m ||
                distance_m(v, t) < config_.success_radius_m) {
              continue;
            }
            double moves = 0.0;
            const double score = evaluate(f, hs, current, &v, t, sensing, moves);
            if (score < best_score) {
              best_score = score;
              d.target = t;
              d.has_via = true;
              d.via = v;
              d.reason = "explore_bent";
            }
          }
        }
      }
    }
    return d;
  }
  const char* name() const override { return entropy_ ? "entropy" : "expected_moves"; }

 private:
  std::vector<Pose2> make_candidates(const ParticleFilter& f, const Estimate& est,
                                     const Hypotheses& hs) const {
    std::vector<Pose2> c;
    const Workspace& ws = f.config().workspace;
    for (int i = 0; i < config_.grid; ++i) {
      for (int j = 0; j < config_.grid; ++j) {
        c.push_back({ws.size_x_m * (i + 0.5) / config_.grid, ws.size_y_m * (j + 0.5) / config_.grid});
      }
    }
    c.push_back(ws.clamp(est.mode));
    c.push_back(est.best);
    // The heaviest subsample particles (a posterior mode is where an aligned move ends).
    std::vector<std::size_t> order(hs.pos.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return hs.weight[a] > hs.weight[b]; });
    const std::size_t take =
        std::min(order.size(), static_cast<std::size_t>(config_.candidate_particles));
    const double r2 = f.config().mode_radius_m * f.config().mode_radius_m;
    for (std::size_t k = 0; k < take; ++k) {
      // The particle, and the local mean around it: a move that ends aligned ends at a mode's
      // centre, not at one of its samples.
      const Pose2 p = hs.pos[order[k]];
      c.push_back(p);
      double sw = 0, sx = 0, sy = 0;
      for (std::size_t i = 0; i < hs.pos.size(); ++i) {
        const double dx = hs.pos[i].x_m - p.x_m, dy = hs.pos[i].y_m - p.y_m;
        if (dx * dx + dy * dy <= r2) {
          sw += hs.weight[i];
          sx += hs.weight[i] * hs.pos[i].x_m;
          sy += hs.weight[i] * hs.pos[i].y_m;
        }
      }
      if (sw > 0) c.push_back({sx / sw, sy / sw});
    }
    return c;
  }

  // Kernel width for the posterior density the subsample stands for: about the spacing of the
  // subsample over the cloud, never below the success radius.
  double kde_bandwidth(const Hypotheses& hs, const Estimate& est) const {
    const double spacing = 2.0 * est.spread_m / std::sqrt(static_cast<double>(hs.pos.size()));
    return std::max(config_.success_radius_m, spacing);
  }

  double density(const Hypotheses& hs, const Pose2& q) const {
    const double inv2b2 = 0.5 / (bandwidth_m_ * bandwidth_m_);
    double d = 0.0;
    for (std::size_t i = 0; i < hs.pos.size(); ++i) {
      const double dx = hs.pos[i].x_m - q.x_m, dy = hs.pos[i].y_m - q.y_m;
      d += hs.weight[i] * std::exp(-(dx * dx + dy * dy) * inv2b2);
    }
    return d;
  }

  // Chance that a posterior N(centre, sigma2 I) puts stop_mass within `radius` of a pose `offset`
  // from its centre, as a soft score in [0, 1] (Rayleigh mass within radius - offset).
  double stop_chance(double offset, double sigma2, double radius) const {
    const double r = std::max(0.0, radius - offset);
    const double mass = 1.0 - std::exp(-r * r / (2.0 * std::max(sigma2, 1e-12)));
    return std::min(1.0, mass / config_.stop_mass);
  }

  // Largest posterior variance of (x, y) at hypothesis `pos` (particle `index`) after the
  // planned readings: (prior precision + temper * Fisher information)^-1 over (x, y, h, gain).
  double predicted_xy_variance(const ParticleFilter& f, std::size_t index, const Pose2& pos,
                               bool continuous_h, double gain_sigma) const {
    Eigen::Matrix4d info = Eigen::Matrix4d::Zero();
    const double h = f.h(index);
    const SignalTables& t = f.tables();
    constexpr double kDr = 0.001, kDh = 0.0025;
    for (const Point& pt : points_) {
      const SignalTable& tab = t.of(pt.kind);
      const double dx = pos.x_m - pt.pose.x_m, dy = pos.y_m - pt.pose.y_m;
      const double r = std::sqrt(dx * dx + dy * dy);
      const DistalIndex di = tab.locate(h);
      const double z = tab.lookup(static_cast<float>(r * r), di);
      const double rp = r + kDr, rm = std::max(0.0, r - kDr);
      const double fr = (tab.lookup(static_cast<float>(rp * rp), di) -
                         tab.lookup(static_cast<float>(rm * rm), di)) / (rp - rm);
      double fh = 0.0;
      if (continuous_h) {
        fh = (tab.lookup(static_cast<float>(r * r), tab.locate(h + kDh)) -
              tab.lookup(static_cast<float>(r * r), tab.locate(h - kDh))) / (2.0 * kDh);
      }
      Eigen::Vector4d g(r > 1e-6 ? fr * dx / r : 0.0, r > 1e-6 ? fr * dy / r : 0.0, fh,
                        gain_sigma > 0.0 ? z : 0.0);
      info.noalias() += (pt.scale * pt.scale) * (g * g.transpose());
    }
    info *= config_.info_temper;
    const double sxy = std::max(prior_xy_m_, 1e-3);
    const double sh = continuous_h ? std::max(prior_h_m_, 1e-3) : 1e-6;
    const double sg = gain_sigma > 0.0 ? gain_sigma : 1e-6;
    info(0, 0) += 1.0 / (sxy * sxy);
    info(1, 1) += 1.0 / (sxy * sxy);
    info(2, 2) += 1.0 / (sh * sh);
    info(3, 3) += 1.0 / (sg * sg);
    const Eigen::Matrix4d cov = info.inverse();
    const double a = cov(0, 0), b = cov(0, 1), c = cov(1, 1);
    return 0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  }

  // Share of the belief that the mirror image of hypothesis `pos` across the line from -> to
  // keeps after the move (0 when `pos` is on the line or its image outside the workspace).
  double mirror_share(const ParticleFilter& f, const Hypotheses& hs, const Pose2& from,
                      const Pose2& to, double length, const Pose2& pos, Pose2* image_out = nullptr) const {
    if (!(length > 0.0)) return 0.0;
    const double ux = (to.x_m - from.x_m) / length, uy = (to.y_m - from.y_m) / length;
    const double rx = pos.x_m - from.x_m, ry = pos.y_m - from.y_m;
    const double along = rx * ux + ry * uy;
    const double off = -rx * uy + ry * ux;  // signed distance from the line
    if (2.0 * std::abs(off) <= config_.success_radius_m) return 0.0;
    const Pose2 mirror{from.x_m + along * ux + off * uy, from.y_m + along * uy - off * ux};
    if (!f.config().workspace.contains(mirror.x_m, mirror.y_m)) return 0.0;
    if (image_out) *image_out = mirror;
    const double dj = density(hs, pos);
    const double dm = density(hs, mirror);
    return dj + dm > 0.0 ? dm / (dj + dm) : 0.0;
  }

  // Squared gap, in sigmas, between the readings the planned points would give if the receiver
  // were at `pos` and at `image` (both at particle `index`'s h).
  double predicted_gap(const ParticleFilter& f, std::size_t index, const Pose2& pos, const Pose2& image) const {
    const double h = f.h(index);
    double gap = 0.0;
    for (const Point& pt : points_) {
      const SignalTable& tab = f.tables().of(pt.kind);
      const DistalIndex di = tab.locate(h);
      auto at = [&](const Pose2& q) {
        const double dx = q.x_m - pt.pose.x_m, dy = q.y_m - pt.pose.y_m;
        return static_cast<double>(tab.lookup(static_cast<float>(dx * dx + dy * dy), di));
      };
      const double d = (at(pos) - at(image)) * pt.scale;
      gap += d * d;
    }
    return gap;
  }

  // Lower is better. `moves_out` gets the expected number of moves (expected_moves kind).
  // `via`: a bent move from -> via -> to (nullptr: straight).
  double evaluate(const ParticleFilter& f, const Hypotheses& hs, const Pose2& from, const Pose2* via,
                  const Pose2& to, const SensingPlan& s, double& moves_out) {
    const std::size_t m = hs.pos.size();
    const Pose2 leg_start[2] = {from, via ? *via : from};
    const Pose2 leg_end[2] = {via ? *via : to, to};
    const int legs = via ? 2 : 1;
    double length = 0.0;
    for (int l = 0; l < legs; ++l) length += distance_m(leg_start[l], leg_end[l]);
    // Features: predicted reading / sigma, with each path point standing for the on-move
    // samples it represents.
    points_.clear();
    for (int l = 0; l < legs && s.current_on_move; ++l) {
      const Pose2 a = leg_start[l], b = leg_end[l];
      const double leg = distance_m(a, b);
      if (!(leg > 0.0)) continue;
      const int steps = std::max(1, static_cast<int>(leg / config_.path_point_spacing_m));
      const double spacing = leg / steps;
      const double per_point = spacing / s.on_move_spacing_m;
      const double wgt = std::sqrt(per_point) / s.on_move_current_sigma_a;
      for (int k = 1; k <= steps; ++k) {
        const double t = static_cast<double>(k) / steps;
        points_.push_back({{a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)},
                           SignalKind::kInputCurrent, wgt});
      }
    }
    if (s.settled_current) {
      points_.push_back({to, SignalKind::kInputCurrent, 1.0 / s.settled_current_sigma_a});
    }
    if (s.settled_voltage) {
      points_.push_back({to, SignalKind::kRectifiedVoltage, 1.0 / s.settled_voltage_sigma_v});
    }
    const std::size_t p = points_.size();
    feat_.assign(m * p, 0.0f);
    for (std::size_t i = 0; i < m; ++i) {
      for (std::size_t k = 0; k < p; ++k) {
        feat_[i * p + k] = static_cast<float>(
            f.expected(hs.index[i], points_[k].pose, points_[k].kind) * points_[k].scale);
      }
    }
    // Expected posterior if hypothesis j is true: post_j(i) ~ w_i exp(-temper D_ij / 2), with D
    // the squared Mahalanobis distance between the readings i and j predict (the expected
    // log-likelihood gap).
    dist_.assign(m * m, 0.0f);
    for (std::size_t i = 0; i < m; ++i) {
      const float* fi = &feat_[i * p];
      for (std::size_t j = i + 1; j < m; ++j) {
        const float* fj = &feat_[j * p];
        float acc = 0.0f;
        for (std::size_t k = 0; k < p; ++k) {
          const float dd = fi[k] - fj[k];
          acc += dd * dd;
        }
        dist_[i * m + j] = dist_[j * m + i] = acc;
      }
    }
    const double half_t = 0.5 * config_.info_temper;
    const double succ2 = config_.success_radius_m * config_.success_radius_m;
    double p1 = 0.0, p2 = 0.0, expected_entropy = 0.0;
    post_.resize(m);
    const bool continuous_h = f.config().distal_mode == DistalMode::kContinuous;
    const double gain_sigma = f.config().gain_prior_sigma;
    for (std::size_t j = 0; j < m; ++j) {
      double total = 0.0;
      for (std::size_t i = 0; i < m; ++i) {
        post_[i] = hs.weight[i] * std::exp(-half_t * dist_[j * m + i]);
        total += post_[i];
      }
      if (entropy_) {
        double h = 0.0;
        for (std::size_t i = 0; i < m; ++i) {
          const double q = post_[i] / total;
          if (q > 0.0) h -= q * std::log(q);
        }
        double image_share = 0.0;
        if (config_.mirror_aware && !via) {
          image_share = mirror_share(f, hs, from, to, length, hs.pos[j]);
        } else if (config_.mirror_aware) {
          // Each leg has its mirror image of j; the other leg's readings tell it apart, as far as
          // the predicted readings differ.
          for (int l = 0; l < legs; ++l) {
            const double leg = distance_m(leg_start[l], leg_end[l]);
            Pose2 image;
            const double share = mirror_share(f, hs, leg_start[l], leg_end[l], leg, hs.pos[j], &image);
            if (share <= 0.0) continue;
            const double confusable = std::exp(-half_t * predicted_gap(f, hs.index[j], hs.pos[j], image));
            const double sh = share * confusable / (share * confusable + (1.0 - share));
            image_share = std::max(image_share, sh);
          }
        }
        if (config_.mirror_aware) {
          if (image_share > 0.0 && image_share < 1.0) {
            h += -image_share * std::log(image_share) -
                 (1.0 - image_share) * std::log(1.0 - image_share);
          }
        }
        expected_entropy += hs.weight[j] * h;
        if (config_.align_bonus > 0.0) {
          // Chance that this move ends within success_radius_m of the truth j, with j told apart
          // from the hypotheses away from the candidate (a move that ends aligned saves the rest).
          const double dxj = hs.pos[j].x_m - to.x_m, dyj = hs.pos[j].y_m - to.y_m;
          if (dxj * dxj + dyj * dyj <= succ2) {
            double near = 0.0;
            for (std::size_t i = 0; i < m; ++i) {
              const double dx = hs.pos[i].x_m - to.x_m, dy = hs.pos[i].y_m - to.y_m;
              if (dx * dx + dy * dy <= succ2) near += post_[i];
            }
            p1 += hs.weight[j] * (1.0 - image_share) * near / total;
          }
        }
        continue;
      }
      // Confusion: the share of the predicted posterior that stays near the truth j (1 when j
      // is told apart from every other hypothesis, 1/k when k of them predict the same readings).
      double near_j = 0.0;
      for (std::size_t i = 0; i < m; ++i) {
        const double dx = hs.pos[i].x_m - hs.pos[j].x_m, dy = hs.pos[i].y_m - hs.pos[j].y_m;
        if (dx * dx + dy * dy <= succ2) near_j += post_[i];
      }
      double share = near_j / total;
      // Mirror: a straight path and its end reading cannot tell j from its mirror image across
      // the path line (same distance to every point of the line). The subsample rarely holds
      // that image, so weigh it by the posterior density there. (This planner plans straight
      // moves only: bent moves are the entropy planner's.)
      const double straight = distance_m(from, to);
      if (straight > 0.0 && via == nullptr) {
        const double ux = (to.x_m - from.x_m) / straight, uy = (to.y_m - from.y_m) / straight;
        const double rx = hs.pos[j].x_m - from.x_m, ry = hs.pos[j].y_m - from.y_m;
        const double along = rx * ux + ry * uy;
        const double off = -rx * uy + ry * ux;  // signed distance from the line
        if (2.0 * std::abs(off) > config_.success_radius_m) {
          const Pose2 mirror{from.x_m + along * ux + off * uy, from.y_m + along * uy - off * ux};
          const double dj = density(hs, hs.pos[j]);
          const double dm =
              f.config().workspace.contains(mirror.x_m, mirror.y_m) ? density(hs, mirror) : 0.0;
          share *= dj + dm > 0.0 ? dj / (dj + dm) : 1.0;
        }
      }
      // Precision: the posterior covariance of (x, y) around j after the move, from the Fisher
      // information of the predicted readings with h and the gain as nuisances (Laplace).
      const double sigma2 = predicted_xy_variance(f, hs.index[j], hs.pos[j], continuous_h,
                                                  gain_sigma);
      const double dxj = hs.pos[j].x_m - to.x_m, dyj = hs.pos[j].y_m - to.y_m;
      const double off_c = std::sqrt(dxj * dxj + dyj * dyj);
      if (off_c <= config_.success_radius_m) {
        p1 += hs.weight[j] * share * stop_chance(off_c, sigma2, config_.stop_radius_m);
      }
      // The next move (to the mode) brings its own approach samples: ask only for centimetres.
      p2 += hs.weight[j] * share * stop_chance(0.0, sigma2, 8.0 * config_.stop_radius_m);
    }
    double remaining = 0.0;
    if (entropy_ && config_.remaining_path_weight > 0.0) {  // an entropy-planner option only
      for (std::size_t j = 0; j < m; ++j) remaining += hs.weight[j] * distance_m(to, hs.pos[j]);
      remaining *= config_.remaining_path_weight;
    }
    if (entropy_) {
      moves_out = 0.0;
      return expected_entropy + config_.path_cost_per_m * (length + remaining) -
             config_.align_bonus * p1;
    }
    const double moves = 1.0 + (1.0 - p1) * (2.0 - p2);
    moves_out = moves;
    return moves + config_.path_cost_per_m * (length + remaining);
  }

  struct Point {
    Pose2 pose;
    SignalKind kind;
    double scale;
  };
  PlannerConfig config_;
  bool entropy_;
  std::vector<Point> points_;
  std::vector<float> feat_, dist_;
  std::vector<double> post_;
  double bandwidth_m_{0.01};
  double prior_xy_m_{0.01};
  double prior_h_m_{0.01};
};

}  // namespace

std::unique_ptr<Planner> make_planner(const PlannerConfig& config) {
  validate(config);
  if (config.kind == "mls") return std::make_unique<MlsPlanner>(config);
  return std::make_unique<InfoPlanner>(config, config.kind == "entropy");
}

}  // namespace ipt::estimator
