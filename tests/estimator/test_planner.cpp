// Planners and the AlignmentSession API, against the analytic stand-in model.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "analytic_model.hpp"
#include "ipt/estimator/alignment_session.hpp"
#include "ipt/estimator/planner.hpp"

namespace ipt::estimator {
namespace {

using model::SignalKind;
using testing::AnalyticModel;

constexpr double kH = 0.2;

double truth_current(const Pose2& gantry, const Pose2& rx) {
  return AnalyticModel().expected(SignalKind::kInputCurrent, distance_m(gantry, rx), kH);
}

// "entropy_bonus": the entropy planner with path cost 3, a 1-nat bonus for ending aligned and a
// 7 mm stop radius (the node's defaults). "entropy_ours": as ipt-bench's ours_i uses it: also
// mirror-aware, half the remaining distance priced, a 2-nat bonus, 9 mm stop radius.
SessionConfig ours(const std::string& planner) {
  SessionConfig c;
  c.filter.distal_m = kH;
  c.filter.resampling = ResamplingPolicy::kEss;
  c.filter.move = MoveStep::kMetropolis;
  c.filter.init = InitLayout::kLowDiscrepancy;
  c.planner.kind = planner == "entropy_bonus" || planner == "entropy_ours" || planner == "entropy_bent" ? "entropy" : planner;
  c.planner.path_cost_per_m = planner == "entropy" ? 2.0 : 0.5;
  if (planner == "entropy_bonus") {
    c.planner.path_cost_per_m = 3.0;
    c.planner.align_bonus = 1.0;
    c.planner.stop_radius_m = 0.007;
  }
  if (planner == "entropy_ours" || planner == "entropy_bent") {
    c.planner.path_cost_per_m = 3.0;
    c.planner.mirror_aware = true;
    c.planner.remaining_path_weight = 0.5;
    c.planner.align_bonus = 2.0;
    c.planner.stop_radius_m = 0.009;
  }
  if (planner == "entropy_bent") c.planner.via_candidates = 6;
  c.fuse_on_move = true;
  c.current_sigma_a = 0.002;
  c.on_move_current_sigma_a = 0.004;
  return c;
}

// Drives one move in a noiseless analytic world: on-move samples every 3 mm, then a settled
// reading at the target.
void sweep(AlignmentSession& s, const Pose2& from, const Pose2& to, const Pose2& rx) {
  const double len = distance_m(from, to);
  for (double d = 0.003; d < len; d += 0.003) {
    const Pose2 p{from.x_m + (to.x_m - from.x_m) * d / len, from.y_m + (to.y_m - from.y_m) * d / len};
    SignalValues v;
    v.input_current_a = truth_current(p, rx);
    s.add_reading(p, v, ReadingMode::kOnMove);
  }
}

void travel(AlignmentSession& s, const Pose2& from, const Pose2& to, const Pose2& rx) {
  sweep(s, from, to, rx);
  SignalValues v;
  v.input_current_a = truth_current(to, rx);
  s.add_reading(to, v, ReadingMode::kSettled);
}

TEST(Planner, MlsGoesToBestParticleAndStopsThere) {
  auto model = std::make_shared<AnalyticModel>();
  AlignmentSession s(model);
  SessionConfig c;
  c.filter.distal_m = kH;
  c.planner.kind = "mls";
  s.start(c, 3);
  const Pose2 rx{0.5, 0.45}, start{0.4, 0.4};
  SignalValues v;
  v.input_current_a = truth_current(start, rx);
  s.add_reading(start, v, ReadingMode::kSettled);
  const Estimate e = s.estimate();
  const PlanDecision d = s.next_pose();
  ASSERT_EQ(d.kind, PlanDecision::Kind::kMove);
  EXPECT_NEAR(d.target.x_m, e.best.x_m, 1e-9);
  EXPECT_NEAR(d.target.y_m, e.best.y_m, 1e-9);
  EXPECT_EQ(s.moves(), 1);
}

// The stopping rule is about the belief, not the signal: at the receiver, with a belief that
// has not yet narrowed down, the planner does not declare alignment.
TEST(Planner, HighSignalAloneDoesNotStop) {
  auto model = std::make_shared<AnalyticModel>();
  AlignmentSession s(model);
  s.start(ours("entropy"), 5);
  const Pose2 rx{0.4, 0.4};
  SignalValues v;
  v.input_current_a = truth_current(rx, rx);  // the peak signal
  s.add_reading(rx, v, ReadingMode::kSettled);
  const PlanDecision d = s.next_pose();
  EXPECT_EQ(d.kind, PlanDecision::Kind::kMove) << "declared aligned on signal level alone";
}

class InfoPlanners : public ::testing::TestWithParam<std::string> {};

// From a start 12 cm from the receiver, each information planner gets there and declares
// alignment (refining at the end), within a few moves and a few millimetres.
TEST_P(InfoPlanners, ReachAndDeclareAlignment) {
  auto model = std::make_shared<AnalyticModel>();
  AlignmentSession s(model);
  s.start(ours(GetParam()), 11);
  const Pose2 rx{0.47, 0.36};
  Pose2 pose{0.37, 0.43};
  SignalValues v;
  v.input_current_a = truth_current(pose, rx);
  s.add_reading(pose, v, ReadingMode::kSettled);
  bool aligned = false;
  const char* last_reason = "";
  for (int k = 0; k < 10 && !aligned; ++k) {
    const PlanDecision d = s.next_pose();
    if (d.kind == PlanDecision::Kind::kAligned) {
      aligned = true;
      break;
    }
    last_reason = d.reason;
    if (d.has_via) {  // a bent move: samples on both legs, no reading at the via point
      sweep(s, pose, d.via, rx);
      pose = d.via;
    }
    travel(s, pose, d.target, rx);
    pose = d.target;
  }
  ASSERT_TRUE(aligned) << GetParam() << " did not declare alignment in 10 moves";
  EXPECT_TRUE(s.converged());
  EXPECT_LE(s.moves(), 5) << GetParam();
  EXPECT_LT(distance_m(pose, rx), 0.004) << GetParam() << " ended " << distance_m(pose, rx) << " m off";
  // The final pose satisfies the stopping rule: most of the belief within the stop radius.
  EXPECT_GE(s.filter().mass_within(pose, s.config().planner.stop_radius_m),
            s.config().planner.stop_mass);
  (void)last_reason;
}

// Given a belief concentrated a few centimetres away, the planner refines to its mode.
TEST_P(InfoPlanners, RefinesToConcentratedMode) {
  auto model = std::make_shared<AnalyticModel>();
  AlignmentSession s(model);
  s.start(ours(GetParam()), 2);
  const Pose2 rx{0.3, 0.5};
  // Readings on a ring of poses around the receiver pin it down.
  for (int k = 0; k < 8; ++k) {
    const double a = 2.0 * M_PI * k / 8.0;
    const Pose2 p{rx.x_m + 0.12 * std::cos(a), rx.y_m + 0.12 * std::sin(a)};
    SignalValues v;
    v.input_current_a = truth_current(p, rx);
    s.add_reading(p, v, ReadingMode::kSettled);
  }
  const Estimate e = s.estimate();
  ASSERT_LT(distance_m(e.mode, rx), 0.003) << "mode " << e.mode.x_m << ", " << e.mode.y_m;
  const PlanDecision d = s.next_pose();
  ASSERT_EQ(d.kind, PlanDecision::Kind::kMove);
  EXPECT_STREQ(d.reason, "refine");
  EXPECT_LT(distance_m(d.target, rx), 0.003);
}

// The stop and the published estimate use the same point: with most of the belief within the
// stop radius of the gantry but the mode 6 mm away, the old rule (stop_mode_m = 0) stops there,
// while stop_mode_m makes a last short move to the mode, and then stops. (system_mission_sim
// once stopped 11 mm off with 90 % of the mass within 9 mm and the mode 6.6 mm off.)
TEST_P(InfoPlanners, StopsWhereTheModeIs) {
  auto model = std::make_shared<AnalyticModel>();
  const Pose2 rx{0.3, 0.5};
  const Pose2 beside{rx.x_m + 0.006, rx.y_m};
  auto pinned = [&](double stop_mode_m) {
    auto s = std::make_unique<AlignmentSession>(model);
    SessionConfig c = ours(GetParam());
    c.planner.stop_radius_m = 0.009;
    c.planner.stop_mode_m = stop_mode_m;
    s->start(c, 2);
    for (int k = 0; k < 8; ++k) {
      const double a = 2.0 * M_PI * k / 8.0;
      const Pose2 p{rx.x_m + 0.12 * std::cos(a), rx.y_m + 0.12 * std::sin(a)};
      SignalValues v;
      v.input_current_a = truth_current(p, rx);
      s->add_reading(p, v, ReadingMode::kSettled);
    }
    SignalValues v;
    v.input_current_a = truth_current(beside, rx);
    s->add_reading(beside, v, ReadingMode::kSettled);
    return s;
  };
  {
    auto s = pinned(0.0);
    const Estimate e = s->estimate();
    ASSERT_LT(distance_m(e.mode, rx), 0.003) << "mode " << e.mode.x_m << ", " << e.mode.y_m;
    ASSERT_GE(s->filter().mass_within(beside, 0.009), 0.9) << "the belief is not within the stop radius";
    EXPECT_EQ(s->next_pose().kind, PlanDecision::Kind::kAligned) << "the rule without the mode stops beside it";
  }
  auto s = pinned(0.0045);
  const PlanDecision d = s->next_pose();
  ASSERT_EQ(d.kind, PlanDecision::Kind::kMove) << "stopped " << distance_m(s->estimate().mode, beside)
                                               << " m from the mode";
  EXPECT_STREQ(d.reason, "refine");
  EXPECT_LT(distance_m(d.target, rx), 0.003);
  travel(*s, beside, d.target, rx);
  const PlanDecision last = s->next_pose();
  EXPECT_EQ(last.kind, PlanDecision::Kind::kAligned) << "no stop at the mode: " << last.reason;
  EXPECT_LE(distance_m(s->estimate().mode, d.target), 0.0045);
}

INSTANTIATE_TEST_SUITE_P(Both, InfoPlanners, ::testing::Values("entropy", "expected_moves", "entropy_bonus",
                                                              "entropy_ours", "entropy_bent"));

// A straight sweep reads alike for the receiver and its mirror image across the sweep line; a
// bent move's second leg tells them apart. From the same coupled starts, the first move of the
// bent planner leaves the belief on the receiver, the straight planner's often split.
TEST(Planner, BentFirstMoveBreaksTheMirrorAmbiguity) {
  auto model = std::make_shared<AnalyticModel>();
  auto mass_on_receiver_after_first_move = [&](const std::string& planner, const Pose2& start, const Pose2& rx,
                                               bool& bent) {
    AlignmentSession s(model);
    s.start(ours(planner), 17);
    SignalValues v;
    v.input_current_a = truth_current(start, rx);
    s.add_reading(start, v, ReadingMode::kSettled);
    const PlanDecision d = s.next_pose();
    EXPECT_EQ(d.kind, PlanDecision::Kind::kMove);
    bent = d.has_via;
    Pose2 pose = start;
    if (d.has_via) {
      sweep(s, pose, d.via, rx);
      pose = d.via;
    }
    travel(s, pose, d.target, rx);
    return s.filter().mass_within(rx, 0.02);
  };
  double straight_sum = 0, bent_sum = 0;
  int bent_moves = 0;
  const Pose2 starts[] = {{0.30, 0.42}, {0.52, 0.28}, {0.45, 0.55}, {0.28, 0.30}, {0.55, 0.50}, {0.33, 0.52}};
  const Pose2 rx{0.42, 0.40};
  for (const Pose2& st : starts) {
    bool b = false;
    const double m_straight = mass_on_receiver_after_first_move("entropy_ours", st, rx, b);
    EXPECT_FALSE(b) << "the straight planner planned a bent move";
    const double m_bent = mass_on_receiver_after_first_move("entropy_bent", st, rx, b);
    bent_moves += b;
    std::printf("start (%.2f, %.2f): mass within 2 cm of the receiver after move 1: straight %.2f, bent %.2f%s\n",
                st.x_m, st.y_m, m_straight, m_bent, b ? "" : " (planned straight)");
    straight_sum += m_straight;
    bent_sum += m_bent;
  }
  EXPECT_GE(bent_moves, 4);
  EXPECT_GT(bent_sum / 6, straight_sum / 6 + 0.15);
}

TEST(Planner, RejectsUnknownKind) {
  PlannerConfig c;
  c.kind = "teleport";
  EXPECT_THROW(make_planner(c), std::invalid_argument);
  c.kind = "entropy";
  c.align_bonus = -1.0;
  EXPECT_THROW(make_planner(c), std::invalid_argument);
  c.align_bonus = 1.0;
  c.remaining_path_weight = -0.5;
  EXPECT_THROW(make_planner(c), std::invalid_argument);
  c.remaining_path_weight = 0.5;
  EXPECT_NO_THROW(make_planner(c));
}

TEST(AlignmentSession, ApiContract) {
  auto model = std::make_shared<AnalyticModel>();
  AlignmentSession s(model);
  SessionConfig c;
  c.filter.distal_m = kH;
  c.planner.kind = "mls";
  c.max_moves = 2;
  EXPECT_THROW(s.next_pose(), std::logic_error);
  s.start(c, 1);
  EXPECT_THROW(s.next_pose(), std::logic_error);  // no settled reading yet
  SignalValues moving;
  moving.input_current_a = 0.3;
  EXPECT_FALSE(s.add_reading({0.1, 0.1}, moving, ReadingMode::kOnMove)) << "fuse_on_move is off";
  SignalValues volts;
  volts.rectified_voltage_v = 20.0;
  EXPECT_FALSE(s.add_reading({0.1, 0.1}, volts, ReadingMode::kSettled)) << "signal is current";
  SignalValues amps;
  amps.input_current_a = 0.2;
  EXPECT_TRUE(s.add_reading({0.1, 0.1}, amps, ReadingMode::kSettled));
  EXPECT_EQ(s.readings(), 1);
  // Never converging (the reading repeats far from anything), it gives up after max_moves.
  for (int k = 0; k < 4; ++k) {
    const PlanDecision d = s.next_pose();
    if (s.gave_up()) break;
    ASSERT_EQ(d.kind, PlanDecision::Kind::kMove);
    s.add_reading(d.target, amps, ReadingMode::kSettled);
  }
  EXPECT_TRUE(s.gave_up());
  EXPECT_EQ(s.moves(), 2);
}

// Pictures never change the run: the cloud has its own generator stream.
TEST(AlignmentSession, DownsampleCloudDoesNotChangeTheRun) {
  auto model = std::make_shared<AnalyticModel>();
  auto run = [&](bool pictures) {
    AlignmentSession s(model);
    s.start(ours("entropy"), 77);
    const Pose2 rx{0.45, 0.5};
    Pose2 pose{0.3, 0.3};
    SignalValues v;
    v.input_current_a = truth_current(pose, rx);
    s.add_reading(pose, v, ReadingMode::kSettled);
    std::vector<double> trail;
    for (int k = 0; k < 3; ++k) {
      if (pictures) {
        const auto cloud = s.downsample_cloud(200);
        double total = 0.0;
        for (const CloudPoint& p : cloud) total += p.weight;
        EXPECT_NEAR(total, 1.0, 1e-4);
        EXPECT_LE(cloud.size(), 200u);
      }
      const PlanDecision d = s.next_pose();
      trail.push_back(d.target.x_m);
      trail.push_back(d.target.y_m);
      if (d.kind != PlanDecision::Kind::kMove) break;
      travel(s, pose, d.target, rx);
      pose = d.target;
    }
    return trail;
  };
  EXPECT_EQ(run(false), run(true));
}

}  // namespace
}  // namespace ipt::estimator
