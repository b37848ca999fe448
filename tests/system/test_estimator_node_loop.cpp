// The ipt-estimator measurement protocol (AlignmentLoop) against a fake outbox and a stand-in
// gantry and sensor, in explicit time: retries keep their ids, duplicates are harmless, silent or
// refusing peers end the run as FAILED with a clear text, and a full loop converges.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>

#include "ipt/estimator_node/alignment_loop.hpp"

namespace ipt::estimator::node {
namespace {

// A smooth, rotationally symmetric signal like I_in: peak at r = 0, flat beyond 0.4 m.
class BumpModel : public model::SignalModel {
 public:
  double expected(model::SignalKind, double r, double h) const override {
    return 0.2 + 0.8 * std::exp(-(r * r) / (2 * 0.08 * 0.08)) * (0.2 / h);
  }
  void valid_distal_range(double& lo, double& hi) const override { lo = 0.1; hi = 0.4; }
  std::string name() const override { return "bump"; }
};

struct FakeOutbox : Outbox {
  struct Cmd { std::uint64_t id; GantryCommandKind kind; Pose2 target; std::vector<Pose2> via; };
  struct Req { std::uint64_t id; Pose2 pose; std::uint64_t gantry_id; };
  std::vector<Cmd> commands;
  std::vector<Req> requests;
  std::vector<EstimateReport> estimates;
  int clouds{0};
  void gantry_command(std::uint64_t id, GantryCommandKind k, const Pose2& t, const std::vector<Pose2>& via, double) override {
    commands.push_back({id, k, t, via});
  }
  void measurement_request(std::uint64_t id, bool, const std::string&, const Pose2& p, double, std::uint64_t g) override {
    requests.push_back({id, p, g});
  }
  void estimate(const EstimateReport& r) override { estimates.push_back(r); }
  void cloud(const CloudReport&) override { ++clouds; }
};

SessionConfig small_session() {
  SessionConfig s;
  s.filter.particles = 2000;
  s.filter.distal_m = 0.2;
  s.planner.kind = "mls";
  s.planner.mls_stop_m = 0.005;
  s.current_sigma_a = 0.005;
  s.max_moves = 25;
  return s;
}

GantryObservation settled(double x, double y, std::uint64_t cmd = 0, std::int64_t t_ns = 1) {
  GantryObservation g;
  g.phase = GantryPhase::kSettled;
  g.pose = {x, y};
  g.command_id = cmd;
  g.result = cmd == 0 ? CommandResult::kNone : CommandResult::kCompleted;
  g.source_time_ns = t_ns;
  return g;
}

class LoopTest : public ::testing::Test {
 public:
  FakeOutbox out;
  ProtocolConfig proto;
  std::unique_ptr<AlignmentLoop> loop;
  void SetUp() override {
    proto.measurement_window_s = 0.5;
    proto.measurement_timeout_s = 1.0;
    proto.measurement_tries = 3;
    proto.cloud_points = 50;
    loop = std::make_unique<AlignmentLoop>(std::make_shared<BumpModel>(), small_session(), proto, out, 1000);
  }
  void start(double t = 0.0) { loop->on_start(StartRequest{42, "node-1", 0.0, 0.0, 7}, t); }
  FakeOutbox& outbox() { return out; }
  AnswerObservation ok(std::uint64_t id, double v) {
    AnswerObservation a;
    a.request_id = id;
    a.value = v;
    a.sample_count = 10;
    return a;
  }
};

TEST_F(LoopTest, RetriesAnUnansweredRequestWithTheSameIdThenFails) {
  loop->on_gantry_state(settled(0.4, 0.4), 0.0);
  start(0.0);
  ASSERT_EQ(out.requests.size(), 1u);
  const auto id = out.requests[0].id;
  double t = 0.0;
  for (; t < 10.0 && loop->running(); t += 0.1) {
    loop->on_gantry_state(settled(0.4, 0.4), t);  // heartbeat: the actuator is alive
    loop->on_tick(t);
  }
  ASSERT_EQ(out.requests.size(), 3u);
  for (const auto& r : out.requests) EXPECT_EQ(r.id, id) << "a retry must reuse the request id";
  EXPECT_EQ(loop->state(), LoopState::kFailed);
  EXPECT_NE(loop->fault_text().find("sensor silent"), std::string::npos) << loop->fault_text();
  EXPECT_EQ(out.estimates.back().state, LoopState::kFailed);
}

TEST_F(LoopTest, DuplicateAnswerIsFusedOnce) {
  loop->on_gantry_state(settled(0.4, 0.4), 0.0);
  start(0.0);
  const auto id = out.requests.at(0).id;
  loop->on_answer(ok(id, 0.3), 0.6);
  loop->on_answer(ok(id, 0.3), 0.7);  // duplicate of the same id
  EXPECT_EQ(loop->session().readings(), 1);
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_EQ(out.commands[0].kind, GantryCommandKind::kMoveTo);
  EXPECT_EQ(loop->state(), LoopState::kMoving);
}

TEST_F(LoopTest, RefusedMoveFailsWithTheActuatorsReason) {
  loop->on_gantry_state(settled(0.4, 0.4), 0.0);
  start(0.0);
  loop->on_answer(ok(out.requests.at(0).id, 0.3), 0.6);
  ASSERT_EQ(out.commands.size(), 1u);
  GantryObservation g = settled(0.4, 0.4, out.commands[0].id);
  g.result = CommandResult::kRefused;
  g.fault_text = "target outside workspace";
  loop->on_gantry_state(g, 0.7);
  EXPECT_EQ(loop->state(), LoopState::kFailed);
  EXPECT_NE(loop->fault_text().find("refused: target outside workspace"), std::string::npos) << loop->fault_text();
}

// With the node's planner (entropy, mirror-aware, via candidates, current fused on the move), a
// first move from a coupled start bends: the command carries the via point, and a retry of the
// unacknowledged command carries the same via point under the same id.
TEST(LoopBent, BentMoveCarriesItsViaPointAndARetryRepeatsIt) {
  SessionConfig sc;
  sc.filter.particles = 1875;
  sc.filter.distal_m = 0.2;
  sc.filter.resampling = ResamplingPolicy::kEss;
  sc.filter.move = MoveStep::kMetropolis;
  sc.planner.kind = "entropy";
  sc.planner.path_cost_per_m = 3.0;
  sc.planner.mirror_aware = true;
  sc.planner.remaining_path_weight = 0.5;
  sc.planner.align_bonus = 2.0;
  sc.planner.stop_radius_m = 0.009;
  sc.planner.via_candidates = 6;
  sc.fuse_on_move = true;
  sc.current_sigma_a = 0.005;
  ProtocolConfig proto;
  proto.measurement_window_s = 0.5;
  FakeOutbox out;
  BumpModel model;
  AlignmentLoop loop(std::make_shared<BumpModel>(), sc, proto, out, 1000);
  loop.on_gantry_state(settled(0.3, 0.4), 0.0);
  loop.on_start(StartRequest{42, "node-1", 0.0, 0.0, 7}, 0.0);
  ASSERT_EQ(out.requests.size(), 1u);
  AnswerObservation a;
  a.request_id = out.requests[0].id;
  a.value = model.expected(model::SignalKind::kInputCurrent, 0.12, 0.2);  // receiver 12 cm away
  a.sample_count = 10;
  loop.on_answer(a, 0.6);
  ASSERT_EQ(out.commands.size(), 1u);
  ASSERT_EQ(out.commands[0].via.size(), 1u) << "the first move did not bend";
  const Pose2 via = out.commands[0].via[0];
  EXPECT_GT(std::hypot(via.x_m - 0.3, via.y_m - 0.4), 0.01);
  for (double t = 0.6; t < 2.0 && out.commands.size() < 2; t += 0.1) loop.on_tick(t);  // no GantryState
  ASSERT_GE(out.commands.size(), 2u);
  EXPECT_EQ(out.commands[1].id, out.commands[0].id);
  ASSERT_EQ(out.commands[1].via.size(), 1u);
  EXPECT_EQ(out.commands[1].via[0].x_m, via.x_m);
  EXPECT_EQ(out.commands[1].via[0].y_m, via.y_m);
  EXPECT_EQ(out.commands[1].target.x_m, out.commands[0].target.x_m);
}

TEST_F(LoopTest, UnacknowledgedMoveIsResentWithTheSameIdAndSilentActuatorFails) {
  loop->on_gantry_state(settled(0.4, 0.4), 0.0);
  start(0.0);
  loop->on_answer(ok(out.requests.at(0).id, 0.3), 0.6);
  for (double t = 0.6; t < 2.5; t += 0.1) loop->on_tick(t);  // states stop arriving
  ASSERT_GE(out.commands.size(), 2u);
  EXPECT_EQ(out.commands[0].id, out.commands[1].id);
  for (double t = 2.5; t < 6.0 && loop->running(); t += 0.1) loop->on_tick(t);
  EXPECT_EQ(loop->state(), LoopState::kFailed);
  EXPECT_NE(loop->fault_text().find("actuator"), std::string::npos) << loop->fault_text();
}

TEST_F(LoopTest, ANewRunGivesARestartedActuatorTheWholeAllowance) {
  // The last state is from an actuator that died long ago; a new run starts, and the restarted
  // actuator's first state arrives 1 s later. The run must not fail on the stale clock, must not
  // measure at the stale pose, and must measure once the fresh SETTLED state arrives.
  loop->on_gantry_state(settled(0.4, 0.4), 0.0);
  start(20.0);
  loop->on_tick(20.0);
  EXPECT_TRUE(loop->running()) << loop->fault_text();
  EXPECT_TRUE(out.requests.empty()) << "measured at a stale pose";
  loop->on_tick(21.0);
  loop->on_gantry_state(settled(0.3, 0.5, 0, 2), 21.0);
  loop->on_tick(21.1);
  EXPECT_TRUE(loop->running()) << loop->fault_text();
  ASSERT_EQ(out.requests.size(), 1u);
  EXPECT_DOUBLE_EQ(out.requests[0].pose.x_m, 0.3);
  // With no state at all after the start, the allowance still runs out.
  loop->on_start(StartRequest{43, "node-1", 0.0, 0.0, 8}, 40.0);
  for (double t = 40.0; t < 50.0 && loop->running(); t += 0.1) loop->on_tick(t);
  EXPECT_EQ(loop->state(), LoopState::kFailed);
  EXPECT_NE(loop->fault_text().find("actuator silent"), std::string::npos) << loop->fault_text();
}

// Issue 12: an actuator killed and restarted mid-run (a new incarnation in its GantryState) forgot
// the move, and the gantry may stand elsewhere. The move under way and the reading under way are
// void; the loop measures again where the new process settles, at the pose it reports.
TEST_F(LoopTest, ARestartedActuatorVoidsTheMoveAndTheReadingUnderWay) {
  auto with = [](GantryObservation g, std::int64_t incarnation) {
    g.incarnation_ns = incarnation;
    return g;
  };
  loop->on_gantry_state(with(settled(0.4, 0.4), 100), 0.0);
  start(0.0);
  loop->on_answer(ok(out.requests.at(0).id, 0.3), 0.6);
  ASSERT_EQ(out.commands.size(), 1u);
  ASSERT_EQ(loop->state(), LoopState::kMoving);
  // Moving: the old process dies, the new one reports SETTLED at its start pose, command 0.
  loop->on_gantry_state(with(settled(0.1, 0.7), 200), 1.0);
  EXPECT_TRUE(loop->running()) << loop->fault_text();
  ASSERT_EQ(out.requests.size(), 2u) << "no reading where the restarted actuator settled";
  EXPECT_DOUBLE_EQ(out.requests[1].pose.x_m, 0.1);
  EXPECT_DOUBLE_EQ(out.requests[1].pose.y_m, 0.7);
  // Measuring: another restart; the reading at (0.1, 0.7) is dropped, its answer not fused.
  const auto voided = out.requests[1].id;
  loop->on_gantry_state(with(settled(0.4, 0.4), 300), 1.2);
  ASSERT_EQ(out.requests.size(), 3u);
  EXPECT_DOUBLE_EQ(out.requests[2].pose.x_m, 0.4);
  loop->on_answer(ok(voided, 0.9), 1.6);
  EXPECT_EQ(loop->session().readings(), 1) << "the reading taken across the restart was fused";
  loop->on_answer(ok(out.requests[2].id, 0.3), 1.7);
  EXPECT_EQ(loop->session().readings(), 2);
  // A restarted controller that lost its position is homed first.
  GantryObservation unknown = with(settled(0.0, 0.0), 400);
  unknown.phase = GantryPhase::kUnknown;
  loop->on_gantry_state(unknown, 2.0);
  ASSERT_FALSE(out.commands.empty());
  EXPECT_EQ(out.commands.back().kind, GantryCommandKind::kHome);
}

TEST_F(LoopTest, GantryFaultEndsTheRun) {
  loop->on_gantry_state(settled(0.4, 0.4), 0.0);
  start(0.0);
  GantryObservation g = settled(0.4, 0.4);
  g.phase = GantryPhase::kFault;
  g.fault_code = 2;
  g.fault_text = "ALARM:2 soft limit";
  loop->on_gantry_state(g, 0.2);
  EXPECT_EQ(loop->state(), LoopState::kFailed);
  EXPECT_NE(loop->fault_text().find("ALARM:2"), std::string::npos) << loop->fault_text();
}

TEST_F(LoopTest, UnknownGantryIsHomedFirst) {
  GantryObservation g;
  g.phase = GantryPhase::kUnknown;
  loop->on_gantry_state(g, 0.0);
  start(0.0);
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_EQ(out.commands[0].kind, GantryCommandKind::kHome);
  EXPECT_TRUE(out.requests.empty()) << "no reading before the gantry has a trusted pose";
  loop->on_gantry_state(settled(0.0, 0.0, out.commands[0].id), 1.0);
  EXPECT_EQ(out.requests.size(), 1u);
}

TEST_F(LoopTest, AControllerStillStartingIsNotHomedUntilReady) {
  // GRBL in bring-up reports UNKNOWN, not ready: HOME would be refused, so the loop waits.
  GantryObservation g;
  g.phase = GantryPhase::kUnknown;
  g.ready = false;
  loop->on_gantry_state(g, 0.0);
  start(0.0);
  loop->on_gantry_state(g, 0.5);
  loop->on_tick(0.5);
  EXPECT_TRUE(out.commands.empty()) << "HOME sent to a controller still starting";
  EXPECT_TRUE(loop->running()) << loop->fault_text();
  g.ready = true;
  loop->on_gantry_state(g, 1.0);
  ASSERT_EQ(out.commands.size(), 1u);
  EXPECT_EQ(out.commands[0].kind, GantryCommandKind::kHome);
  // The actuator dies before acknowledging HOME; the run fails. A second run on the same loop
  // (the node keeps one for its life) against a restarted controller still starting must wait for
  // ready and then send its own HOME: nothing of the first run's command is left outstanding.
  for (double t = 1.0; t < 10.0 && loop->running(); t += 0.1) loop->on_tick(t);
  ASSERT_EQ(loop->state(), LoopState::kFailed);
  const std::size_t sent = out.commands.size();
  g.ready = false;
  loop->on_gantry_state(g, 20.0);
  loop->on_start(StartRequest{43, "node-1", 0.0, 0.0, 8}, 20.0);
  for (double t = 20.0; t < 21.0; t += 0.1) {
    loop->on_gantry_state(g, t);
    loop->on_tick(t);
  }
  EXPECT_EQ(out.commands.size(), sent) << "a command sent to a controller still starting";
  g.ready = true;
  loop->on_gantry_state(g, 21.0);
  ASSERT_EQ(out.commands.size(), sent + 1) << "the second run never homed";
  EXPECT_EQ(out.commands.back().kind, GantryCommandKind::kHome);
  EXPECT_NE(out.commands.back().id, out.commands[0].id);
  EXPECT_TRUE(loop->running()) << loop->fault_text();
}

// Runs the loop against a stand-in gantry (moves at once) and sensor (answers `signal(r)`, r the
// distance from the pose to the hidden receiver) until the run ends or 600 s pass.
void run_closed_loop(LoopTest& f, AlignmentLoop& loop, const Pose2& truth, const std::function<double(double)>& signal) {
  Pose2 pose{0.4, 0.4};
  double t = 0.0;
  std::int64_t t_ns = 1;
  FakeOutbox& out = f.outbox();
  loop.on_gantry_state(settled(pose.x_m, pose.y_m, 0, t_ns), t);
  loop.on_start(StartRequest{42, "node-1", 0.0, 0.0, 7}, t);
  std::size_t answered = 0, moved = 0;
  while (loop.running() && t < 600.0) {
    t += 0.1;
    t_ns += 100000000;
    if (out.commands.size() > moved) {
      pose = out.commands.back().target;
      loop.on_gantry_state(settled(pose.x_m, pose.y_m, out.commands.back().id, t_ns), t);
      moved = out.commands.size();
    } else if (out.requests.size() > answered) {
      const auto& r = out.requests.back();
      AnswerObservation a;
      a.request_id = r.id;
      a.value = signal(distance_m(r.pose, truth));
      a.sample_count = 10;
      loop.on_answer(a, t);
      answered = out.requests.size();
    } else {
      loop.on_gantry_state(settled(pose.x_m, pose.y_m, moved ? out.commands.back().id : 0, t_ns), t);
    }
    loop.on_tick(t);
  }
}

TEST_F(LoopTest, ClosedLoopConvergesOnTheHiddenReceiver) {
  const Pose2 truth{0.55, 0.30};
  BumpModel plant;
  run_closed_loop(*this, *loop, truth, [&](double r) { return plant.expected(model::SignalKind::kInputCurrent, r, 0.2); });
  ASSERT_EQ(loop->state(), LoopState::kConverged) << loop->fault_text();
  const auto& last = out.estimates.back();
  const double err = distance_m(last.estimate.best, truth);
  EXPECT_LT(err, 0.01) << "best (" << last.estimate.best.x_m << ", " << last.estimate.best.y_m << ") after "
                       << last.moves << " moves";
  EXPECT_TRUE(last.converged);
  EXPECT_GT(out.clouds, 0);
}

TEST(AlignmentConsistency, AReadingFarBelowTheModelsPeakContradictsADeclaredAlignment) {
  // The check the loop applies before it reports CONVERGED: the final reading, above the far-field
  // floor, must reach half of what the model expects at the estimated pose and h.
  BumpModel m;
  const auto kind = model::SignalKind::kInputCurrent;
  const double peak = m.expected(kind, 0.0, 0.2);    // 1.0 A
  const double floor = m.expected(kind, 1.0, 0.2);   // 0.2 A
  EXPECT_EQ(alignment_inconsistency(m, kind, peak, 0.0, 0.2, 0.5), "");
  EXPECT_EQ(alignment_inconsistency(m, kind, floor + 0.9 * (peak - floor), 0.0, 0.2, 0.5), "") << "a 10% gain error is no contradiction";
  const std::string why = alignment_inconsistency(m, kind, floor + 0.01, 0.0, 0.2, 0.5);
  EXPECT_NE(why.find("I_in 0.21 A rose 1% of the model's 0.2->1 A"), std::string::npos) << why;
  // Off the peak the expectation is lower, so the same reading can agree there.
  EXPECT_EQ(alignment_inconsistency(m, kind, 0.5, 0.1, 0.2, 0.5), "");
  EXPECT_EQ(alignment_inconsistency(m, kind, floor, 0.0, 0.2, 0.0), "") << "0 turns the check off";
}

TEST_F(LoopTest, HonestReadingsPassTheConsistencyCheckAtFullStrictness) {
  // The closed loop converges with the check at 0.9: honest readings at the final pose agree.
  proto.converge_min_fraction = 0.9;
  loop = std::make_unique<AlignmentLoop>(std::make_shared<BumpModel>(), small_session(), proto, out, 1000);
  BumpModel plant;
  run_closed_loop(*this, *loop, {0.55, 0.30}, [&](double r) { return plant.expected(model::SignalKind::kInputCurrent, r, 0.2); });
  EXPECT_EQ(loop->state(), LoopState::kConverged) << loop->fault_text();
  // The loop does apply it: a plant 0.5% weaker than the model, judged at 99.9%, is refused.
  out = FakeOutbox{};
  proto.converge_min_fraction = 0.999;
  loop = std::make_unique<AlignmentLoop>(std::make_shared<BumpModel>(), small_session(), proto, out, 1000);
  run_closed_loop(*this, *loop, {0.55, 0.30}, [&](double r) {
    return 0.2 + 0.995 * (plant.expected(model::SignalKind::kInputCurrent, r, 0.2) - 0.2);
  });
  EXPECT_EQ(loop->state(), LoopState::kFailed);
  EXPECT_NE(loop->fault_text().find("inconsistent alignment at ("), std::string::npos) << loop->fault_text();
}

TEST_F(LoopTest, OnMoveSamplesAreStampedWithTheInterpolatedPose) {
  SessionConfig cfg = small_session();
  cfg.fuse_on_move = true;
  loop = std::make_unique<AlignmentLoop>(std::make_shared<BumpModel>(), cfg, proto, out, 1000);
  const std::int64_t s = 1'000'000'000;
  loop->on_gantry_state(settled(0.4, 0.4, 0, 1 * s), 0.0);
  start(0.0);
  loop->on_answer(ok(out.requests.at(0).id, 0.3), 0.6);
  ASSERT_EQ(loop->state(), LoopState::kMoving);
  const auto id = out.commands.at(0).id;
  // A sample before the move is acknowledged is not used: its pose is not known to be on this path.
  loop->on_transmitter_sample(0.3, 2 * s, 0.7);
  GantryObservation g = settled(0.4, 0.4, id, 2 * s);
  g.phase = GantryPhase::kMoving;
  g.result = CommandResult::kAccepted;
  loop->on_gantry_state(g, 0.8);
  loop->on_transmitter_sample(0.31, 2 * s + s / 10, 0.85);  // between two states: fused
  g.pose = {0.41, 0.40};
  g.source_time_ns = 2 * s + s / 5;
  loop->on_gantry_state(g, 0.9);
  EXPECT_EQ(loop->session().on_move_samples(), 1);
  loop->on_transmitter_sample(0.31, 2 * s + 3 * s / 10, 0.95);  // newer than every state: waits
  EXPECT_EQ(loop->session().on_move_samples(), 1);
  g.pose = {0.42, 0.40};
  g.source_time_ns = 5 * s;  // a 2.8 s gap between states cannot stamp a sample
  loop->on_gantry_state(g, 1.0);
  EXPECT_EQ(loop->session().on_move_samples(), 1);
  EXPECT_EQ(loop->session().readings(), 1) << "on-move samples are not settled readings";
}

// A mission's single h with a continuous-h filter (the node's default, as benchmarked): the prior
// is h +- known_distal_uncertainty_m inside the model's range; 0 keeps the 2D filter at h.
TEST(LoopPrior, KnownDistalWithContinuousHIsAnIntervalAroundIt) {
  FakeOutbox out;
  ProtocolConfig proto;
  proto.known_distal_uncertainty_m = 0.03;
  SessionConfig cfg = small_session();
  cfg.filter.distal_mode = DistalMode::kContinuous;
  AlignmentLoop loop(std::make_shared<BumpModel>(), cfg, proto, out, 1);
  loop.on_start(StartRequest{1, "node-1", 0.2, 0.2, 7}, 0.0);
  const FilterConfig& f = loop.session().config().filter;
  EXPECT_EQ(f.distal_mode, DistalMode::kContinuous);
  EXPECT_NEAR(f.distal_lo_m, 0.17, 1e-12);
  EXPECT_NEAR(f.distal_hi_m, 0.23, 1e-12);
  // Clipped to the model's range [0.1, 0.4].
  loop.on_start(StartRequest{2, "node-1", 0.39, 0.39, 7}, 1.0);
  EXPECT_NEAR(loop.session().config().filter.distal_hi_m, 0.4, 1e-12);

  proto.known_distal_uncertainty_m = 0.0;
  AlignmentLoop fixed(std::make_shared<BumpModel>(), cfg, proto, out, 100);
  fixed.on_start(StartRequest{3, "node-1", 0.2, 0.2, 7}, 0.0);
  EXPECT_EQ(fixed.session().config().filter.distal_mode, DistalMode::kFixed);
  EXPECT_NEAR(fixed.session().config().filter.distal_m, 0.2, 1e-12);
}

}  // namespace
}  // namespace ipt::estimator::node
