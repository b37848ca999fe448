// Next-pose planners: given the posterior and the gantry pose, where should the gantry go next,
// or is it aligned?
//
//   mls             the paper's rule: go to the highest-weight particle; aligned when that
//                   particle is within mls_stop_m of the gantry.
//   expected_moves  picks, among candidate poses, the one that minimises the expected number of
//                   moves still needed plus a path-length cost. For each candidate it predicts,
//                   on a posterior subsample, the readings the move would produce (the settled
//                   reading at the candidate and, when the transmitter current is sampled on the
//                   move, the samples along the straight path) and from them the posterior each
//                   hypothesis would leave behind: P1 = chance that the move ends aligned,
//                   P2 = chance that the next move will. E[moves] = 1 + (1 - P1)(2 - P2).
//   entropy         same prediction, minimises the expected posterior entropy instead (minus
//                   align_bonus times the chance that the move ends aligned, plus the path cost;
//                   optionally counting the mirror ambiguity of a straight move, mirror_aware,
//                   and pricing the expected distance left after the move,
//                   remaining_path_weight).
// The two information planners share the stopping rule and the final refinement, both about the
// belief, not the signal level (the signal is flat at the peak and says little about a few
// millimetres there):
//   aligned         posterior mass within stop_radius_m of the gantry >= stop_mass, and the
//                   mode (the published estimate) within stop_mode_m of the gantry: the gantry
//                   stops where the estimate is;
//   refine          not aligned, but the mass within stop_radius_m of the mode is: move there
//                   (also the last short move when only the mode is too far from the gantry);
//   explore         otherwise, pick the best candidate by the planner's score
//                   ("explore_bent" when it is a bent move through a via point; "exploit" when
//                   the mode holds exploit_mass).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "ipt/estimator/particle_filter.hpp"
#include "ipt/estimator/random.hpp"
#include "ipt/estimator/types.hpp"

namespace ipt::estimator {

struct PlannerConfig {
  std::string kind{"mls"};  // mls | expected_moves | entropy
  double mls_stop_m{0.01};

  double stop_radius_m{0.005};
  double stop_mass{0.9};
  // The stop also needs the mode within this distance of the gantry (0: no such condition).
  // Without it the gantry could stop with 90 % of the mass within stop_radius_m but the mode,
  // which is what the estimator publishes and the mission reports, several mm away on the far
  // side: the gantry then sits up to mode error + stop_radius_m from the receiver.
  double stop_mode_m{0.0};

  int subsample{48};             // posterior particles the predictions are made on
  int grid{6};                   // grid x grid candidate poses over the workspace
  int candidate_particles{24};   // plus this many subsample particles as candidates
  double success_radius_m{0.01}; // a hypothesis this close to the pose counts as aligned
  double path_cost_per_m{0.5};   // moves per metre of travel: trades moves against path/time
  double path_point_spacing_m{0.015};
  double info_temper{0.25};      // shrinks predicted information: the model is not perfect
  // Exploit: when the mode (mass within FilterConfig::mode_radius_m) holds at least this much,
  // go to it instead of scoring candidates. 0 disables.
  double exploit_mass{0.0};
  // entropy: nats subtracted per unit chance that the move ends aligned (within success_radius_m
  // of the truth, told apart from the rest). 0 = pure information.
  double align_bonus{0.0};
  // entropy: count the mirror ambiguity of a straight move. Every reading of a move lies on one
  // line, so a hypothesis off the line and its mirror image across it predict the same readings;
  // the subsample rarely holds that image, so without this the planner believes a sweep through
  // the middle of a broad belief resolves it. The image keeps the share of the mass the
  // posterior density gives it (0 outside the workspace): its binary entropy is added, and the
  // chance of ending aligned shrinks by it (the rule the expected_moves planner already uses).
  bool mirror_aware{false};
  // Lookahead on travel: the move after this one goes from the candidate to the receiver, so a
  // candidate also pays remaining_path_weight x path cost x its expected distance to the
  // hypotheses (entropy planner only). 0 prices only this move's own length.
  double remaining_path_weight{0.0};
  // entropy: also score bent moves, one command through a via point, for the best `via_candidates`
  // straight candidates (via at the middle of the straight move, offset sideways by
  // via_offsets x its length, both sides). Readings on two legs that are not on one line break
  // the mirror ambiguity a straight move leaves. Only when the current is sampled on the move
  // (SensingPlan::current_on_move). 0 = straight moves only.
  int via_candidates{0};
  std::vector<double> via_offsets{0.25, 0.5};
};

void validate(const PlannerConfig& config);

// What the planner may assume the next move will observe.
struct SensingPlan {
  bool settled_current{true};
  double settled_current_sigma_a{0.003};
  bool settled_voltage{false};
  double settled_voltage_sigma_v{0.3};
  bool current_on_move{false};
  double on_move_spacing_m{0.003};  // gantry speed / sample rate
  double on_move_current_sigma_a{0.005};
};

struct PlanDecision {
  enum class Kind {
    kMove,     // command the gantry to `target`
    kAligned,  // stopping rule met at the current pose
  };
  Kind kind{Kind::kMove};
  Pose2 target;
  // A bent move: travel to `via` first, then on to `target`, in one command (no reading at via).
  bool has_via{false};
  Pose2 via;
  const char* reason{""};  // "mls", "explore", "explore_bent", "exploit", "refine", "converged", "max_moves"
  double expected_moves{0.0};
};

class Planner {
 public:
  virtual ~Planner() = default;
  virtual PlanDecision plan(const ParticleFilter& filter, const Estimate& estimate,
                            const Pose2& current, const SensingPlan& sensing, Rng& rng) = 0;
  virtual const char* name() const = 0;
};

// Throws std::invalid_argument for an unknown kind or bad parameters.
std::unique_ptr<Planner> make_planner(const PlannerConfig& config);

// The shared stopping rule.
bool posterior_concentrated(const ParticleFilter& filter, const Estimate& estimate,
                            const PlannerConfig& config);

}  // namespace ipt::estimator
