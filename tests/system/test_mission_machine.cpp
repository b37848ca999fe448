// The mission state machine against a fake outbox in explicit time: the happy path integrates the
// energy and ends DONE; every fault ends FAILED with a text naming it; ABORT and duplicates.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>

#include "ipt/mission/mission_journal.hpp"
#include "ipt/mission/mission_machine.hpp"

#include <cstdio>
#include <fstream>
#include <unistd.h>

namespace ipt::mission {
namespace {

struct FakeOutbox : Outbox {
  bool reachable{true};
  std::vector<std::uint64_t> starts, cancels, stops;
  std::vector<Status> statuses;
  std::vector<std::pair<std::uint64_t, Pose>> moves;
  bool estimator_reachable() override { return reachable; }
  void alignment_start(std::uint64_t id, const std::string&, double, double, std::uint64_t) override { starts.push_back(id); }
  void alignment_cancel(std::uint64_t id) override { cancels.push_back(id); }
  void gantry_move(std::uint64_t id, const Pose& p) override { moves.emplace_back(id, p); }
  void gantry_stop(std::uint64_t id) override { stops.push_back(id); }
  void measurement_request(std::uint64_t, bool, const std::string&, const Pose&, double, std::uint64_t) override {}
  void node_data_ack(const std::string&, std::uint32_t, std::uint32_t) override {}
  void status(const Status& s) override { statuses.push_back(s); }
};

class MissionTest : public ::testing::Test {
 protected:
  FakeOutbox out;
  MissionConfig cfg;
  std::unique_ptr<MissionMachine> m;
  double t{0.0};
  std::int64_t wall{1'000'000'000};
  std::int64_t tx_ns{0};
  std::int64_t incarnation{1};  // of the actuator process
  Pose gantry_pose{0.4, 0.4};

  void SetUp() override {
    cfg.target_energy_j = 10.0;
    cfg.assumed_efficiency = 0.4;
    ModelHooks hooks;  // no model: the assumed efficiency is used
    m = std::make_unique<MissionMachine>(cfg, out, hooks, [this] { return wall; }, 1);
  }
  void gantry(GantryPhase phase = GantryPhase::kSettled, std::uint64_t cmd = 0,
              CommandResult r = CommandResult::kNone, const std::string& text = "", bool ready = true) {
    GantryObservation g;
    g.phase = phase;
    g.ready = ready;
    g.pose = gantry_pose;
    g.incarnation_ns = incarnation;
    g.command_id = cmd;
    g.result = r;
    g.fault_text = text;
    m->on_gantry_state(g, t);
  }
  void estimate(RunState s, std::uint64_t mission, const std::string& fault = "") {
    EstimateObservation e;
    e.mission_id = mission;
    e.run_state = s;
    e.moves = 5;
    e.readings = 6;
    e.estimate = {0.55, 0.30};
    e.estimate_h_m = 0.2;
    e.fault_text = fault;
    m->on_estimate(e, t);
  }
  void tx(double p_in_w = 25.0) {
    tx_ns += 50'000'000;  // 20 Hz
    TransmitterObservation o{p_in_w / 40.0, 40.0, p_in_w, true, tx_ns};
    m->on_transmitter(o, t);
  }
  // Advances time with live peers (gantry heartbeat, sensor stream, estimator heartbeat).
  void run(double seconds, bool sensor = true, bool actuator = true, std::uint64_t est_mission = 0) {
    for (double end = t + seconds; t < end; t += 0.05) {
      if (sensor) tx();
      if (actuator) gantry();
      if (est_mission) estimate(RunState::kRunning, est_mission);
      m->on_tick(t);
    }
  }
  void command(CommandKind k, std::uint64_t id) {
    Command c;
    c.command_id = id;
    c.kind = k;
    m->on_command(c, t);
  }
  void start_recharge() {
    gantry();
    estimate(RunState::kIdle, 0);
    tx();
    command(CommandKind::kRecharge, 7);
    ASSERT_EQ(m->phase(), Phase::kAligning);
    ASSERT_EQ(out.starts.size(), 1u);
  }
};

TEST_F(MissionTest, RechargeAlignsChargesToTargetAndEndsDone) {
  start_recharge();
  const auto id = m->status().mission_id;
  run(1.0, true, true, id);
  estimate(RunState::kConverged, id);
  ASSERT_EQ(m->phase(), Phase::kCharging);
  run(2.0);
  // 25 W in at 40 % -> 10 W out: 10 J take about 1 s.
  EXPECT_EQ(m->phase(), Phase::kDone) << m->status().error_text;
  EXPECT_GE(m->status().energy_delivered_j, 10.0);
  EXPECT_LT(m->status().energy_delivered_j, 10.6);
  EXPECT_NEAR(m->status().efficiency, 0.4, 1e-9);
  EXPECT_NE(m->status().result.find("collect skipped"), std::string::npos) << m->status().result;
  EXPECT_EQ(m->status().moves, 5u);
  EXPECT_DOUBLE_EQ(m->status().estimate.x_m, 0.55);
}

// Restart of ipt-mission (issue 12): the journal of the old process, handed to a new machine.
class MissionResume : public MissionTest {
 protected:
  std::vector<Snapshot> journal;
  void SetUp() override {
    MissionTest::SetUp();
    m->set_journal([this](const Snapshot& s) { journal.push_back(s); });
  }
  // A new process: a fresh machine (new outbox history), resumed from the last snapshot.
  void restart() {
    ASSERT_FALSE(journal.empty());
    const Snapshot last = journal.back();
    out = FakeOutbox{};
    ModelHooks hooks;
    m = std::make_unique<MissionMachine>(cfg, out, hooks, [this] { return wall; }, 1000);
    t += 3.0;  // the restart took 3 s
    wall += 3'000'000'000;
    m->resume(last, t);
  }
};

TEST_F(MissionResume, ChargingGoesOnWithTheEnergyDeliveredSoFar) {
  start_recharge();
  const auto id = m->status().mission_id;
  estimate(RunState::kConverged, id);
  run(0.5);  // about 5 J of 10
  ASSERT_EQ(m->phase(), Phase::kCharging);
  const double before = journal.back().status.energy_delivered_j;
  EXPECT_GT(before, 3.0) << "the journal follows the energy joule by joule";
  restart();
  ASSERT_FALSE(out.statuses.empty()) << "MissionStatus goes out at once";
  EXPECT_EQ(out.statuses.front().mission_id, id) << "the same mission, not a new one";
  EXPECT_EQ(out.statuses.front().phase, Phase::kCharging);
  EXPECT_DOUBLE_EQ(out.statuses.front().energy_delivered_j, before);
  run(1.0);
  EXPECT_EQ(m->phase(), Phase::kDone) << m->status().error_text;
  EXPECT_GE(m->status().energy_delivered_j, 10.0);
  EXPECT_LT(m->status().energy_delivered_j, 10.6) << "the joules before the restart are not delivered twice";
  EXPECT_GT(m->status().duration_s, 3.0) << "the duration goes on across the restart";
}

TEST_F(MissionResume, AligningResendsStartForTheSameMission) {
  start_recharge();
  const auto id = m->status().mission_id;
  run(0.5, true, true, id);
  restart();
  EXPECT_EQ(m->phase(), Phase::kAligning);
  estimate(RunState::kIdle, 0);  // the estimator is seen again, idle (it restarted too)
  run(0.2);
  ASSERT_FALSE(out.starts.empty()) << "START re-sent";
  EXPECT_EQ(out.starts.back(), id);
  estimate(RunState::kConverged, id);
  EXPECT_EQ(m->phase(), Phase::kCharging);
}

TEST_F(MissionResume, ARedeliveredCommandIsNotANewMission) {
  start_recharge();
  const auto id = m->status().mission_id;
  restart();
  command(CommandKind::kRecharge, 7);  // the same command id, seen again after the restart
  EXPECT_EQ(m->status().mission_id, id);
}

TEST_F(MissionResume, CharacterizingCannotResumeAndSaysSo) {
  gantry();
  estimate(RunState::kIdle, 0);
  tx();
  command(CommandKind::kCharacterize, 8);
  ASSERT_EQ(m->phase(), Phase::kCharacterizing);
  m->on_tick(t);
  restart();
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_EQ(m->status().error_text, "mission process restarted in CHARACTERIZING: it cannot be resumed");
  ASSERT_FALSE(out.statuses.empty());
  EXPECT_EQ(out.statuses.back().phase, Phase::kFailed) << "said on MissionStatus at once";
}

TEST_F(MissionResume, AFinishedMissionIsShownAgainAndNothingIsSent) {
  start_recharge();
  const auto id = m->status().mission_id;
  estimate(RunState::kConverged, id);
  run(2.0);
  ASSERT_EQ(m->phase(), Phase::kDone);
  restart();
  EXPECT_EQ(m->phase(), Phase::kDone);
  EXPECT_EQ(m->status().mission_id, id);
  EXPECT_TRUE(out.starts.empty());
  run(0.5);
  EXPECT_EQ(m->phase(), Phase::kDone);
}

TEST_F(MissionTest, AnEstimatorThatComesBackIdleGetsStartAgain) {
  start_recharge();
  const auto id = m->status().mission_id;
  run(0.5, true, true, id);  // it took the mission
  ASSERT_EQ(out.starts.size(), 1u);
  estimate(RunState::kIdle, 0);  // restarted: idle, another (no) mission
  ASSERT_EQ(out.starts.size(), 2u) << "START re-sent at once";
  EXPECT_EQ(out.starts.back(), id);
  estimate(RunState::kIdle, 0);
  EXPECT_EQ(out.starts.size(), 2u) << "not again until it answers or control_retry_s passes";
  estimate(RunState::kRunning, id);
  estimate(RunState::kConverged, id);
  EXPECT_EQ(m->phase(), Phase::kCharging);
}

TEST(MissionJournalFile, RoundTripAndTornOrForeignFilesAreNotResumed) {
  char dir[] = "/tmp/ipt-journal-XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const std::string path = std::string(dir) + "/mission-state.json";
  MissionJournal j(path, "vehicle-1");
  EXPECT_FALSE(j.load()) << "no file: nothing to resume";
  Snapshot s;
  s.kind = CommandKind::kRecharge;
  s.status.mission_id = 1797472577462584606ULL;
  s.status.command_id = 42;
  s.status.node_id = "node-3";
  s.status.phase = Phase::kCollecting;
  s.status.energy_delivered_j = 30.13;
  s.status.records_collected = 56;
  s.chunks_seen = {3, 4, 9};
  j.save(s);
  const auto back = j.load();
  ASSERT_TRUE(back);
  EXPECT_EQ(back->status.mission_id, s.status.mission_id);
  EXPECT_EQ(back->status.phase, Phase::kCollecting);
  EXPECT_DOUBLE_EQ(back->status.energy_delivered_j, 30.13);
  EXPECT_EQ(back->chunks_seen, s.chunks_seen);
  EXPECT_FALSE(MissionJournal(path, "vehicle-2").load()) << "another vehicle's journal is not resumed";
  EXPECT_EQ(access((path + ".bad").c_str(), F_OK), 0) << "and is kept aside";
  j.save(s);
  { std::ofstream(path) << "{\"version\": 1, \"vehicle_id\": \"vehicle-1\", \"kind\""; }  // torn by hand
  EXPECT_FALSE(j.load());
  std::remove((path + ".bad").c_str());
  std::remove(path.c_str());
  rmdir(dir);
}

// Issue 12: the actuator killed and restarted while charging. The new process (another incarnation)
// first reports it is starting, then SETTLED at home: the charge pauses (no energy counted away
// from the pose), the gantry is sent back once ready, and charging goes on when it SETTLED there.
TEST_F(MissionTest, ActuatorRestartWhileChargingMovesBackAndPausesTheCharge) {
  start_recharge();
  const auto id = m->status().mission_id;
  run(0.5, true, true, id);
  estimate(RunState::kConverged, id);
  ASSERT_EQ(m->phase(), Phase::kCharging);
  run(0.3);
  const double before = m->status().energy_delivered_j;
  ASSERT_GT(before, 0.0);
  incarnation = 2;
  gantry_pose = {0.002, 0.002};
  gantry(GantryPhase::kHoming, 0, CommandResult::kNone, "", false);
  for (int i = 0; i < 20; ++i) tx();
  EXPECT_TRUE(out.moves.empty()) << "a move sent before the restarted actuator is ready is refused";
  run(0.5);  // SETTLED at home, ready
  ASSERT_EQ(out.moves.size(), 1u);
  EXPECT_DOUBLE_EQ(out.moves[0].second.x_m, 0.4);
  EXPECT_DOUBLE_EQ(out.moves[0].second.y_m, 0.4);
  EXPECT_DOUBLE_EQ(m->status().energy_delivered_j, before) << "energy counted away from the charging pose";
  EXPECT_EQ(m->phase(), Phase::kCharging);
  const auto back = out.moves[0].first;
  gantry_pose = {0.4, 0.4};
  gantry(GantryPhase::kSettled, back, CommandResult::kCompleted);
  run(2.0);
  EXPECT_EQ(m->phase(), Phase::kDone) << m->status().error_text;
  EXPECT_GE(m->status().energy_delivered_j, 10.0);
  EXPECT_EQ(out.moves.size(), 1u);
}

// A restarted actuator that never comes back ready ends the charge FAILED, saying so.
TEST_F(MissionTest, ActuatorRestartWhileChargingThatNeverGetsReadyFails) {
  start_recharge();
  const auto id = m->status().mission_id;
  run(0.5, true, true, id);
  estimate(RunState::kConverged, id);
  ASSERT_EQ(m->phase(), Phase::kCharging);
  incarnation = 2;
  for (int i = 0; i < 400 && m->phase() == Phase::kCharging; ++i) {
    t += 0.05;
    tx();
    gantry(GantryPhase::kUnknown, 0, CommandResult::kNone, "", false);
    m->on_tick(t);
  }
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("actuator restarted while charging"), std::string::npos) << m->status().error_text;
}

TEST_F(MissionTest, EnergyIsNotIntegratedAcrossAGapInTheStream) {
  start_recharge();
  estimate(RunState::kConverged, m->status().mission_id);
  tx();
  tx_ns += 1'000'000'000;  // one second of lost samples
  tx();
  EXPECT_LT(m->status().energy_delivered_j, 1.0) << "a 1 s gap must not count as 10 J";
}

TEST_F(MissionTest, GantryFaultDuringAlignmentFails) {
  start_recharge();
  run(0.5, true, true, m->status().mission_id);
  gantry(GantryPhase::kFault, 0, CommandResult::kNone, "ALARM:1 hard limit");
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("ALARM:1 hard limit"), std::string::npos) << m->status().error_text;
  EXPECT_EQ(out.cancels.size(), 1u) << "the estimator run is cancelled";
}

TEST_F(MissionTest, RefusedMoveFails) {
  start_recharge();
  gantry(GantryPhase::kSettled, 99, CommandResult::kRefused, "outside workspace");
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("move refused"), std::string::npos) << m->status().error_text;
}

TEST_F(MissionTest, SilentActuatorFails) {
  start_recharge();
  run(cfg.actuator_silent_s + 2.0, true, false, m->status().mission_id);
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("actuator silent"), std::string::npos) << m->status().error_text;
}

TEST_F(MissionTest, SilentSensorFails) {
  start_recharge();
  // faults.sensor_silent_s (6 s) covers a supervised restart of ipt-sensor: 5 s of silence is
  // not yet a fault, 7 s is.
  run(5.0, false, true, m->status().mission_id);
  EXPECT_EQ(m->phase(), Phase::kAligning) << m->status().error_text;
  run(2.0, false, true, m->status().mission_id);
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("sensor silent"), std::string::npos) << m->status().error_text;
}

TEST_F(MissionTest, EstimatorFailureIsReported) {
  start_recharge();
  estimate(RunState::kFailed, m->status().mission_id, "no convergence within 30 moves");
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("estimator: no convergence"), std::string::npos) << m->status().error_text;
}

TEST_F(MissionTest, ActuatorNeverSeenFailsAfterTheStartupWait) {
  estimate(RunState::kIdle, 0);
  command(CommandKind::kRecharge, 1);
  ASSERT_EQ(m->phase(), Phase::kAligning);
  for (; t < cfg.startup_wait_s + 1.0; t += 0.1) m->on_tick(t);
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("actuator never seen"), std::string::npos) << m->status().error_text;
  EXPECT_TRUE(out.starts.empty());
}

TEST_F(MissionTest, DuplicateCommandIgnoredAndAbortStopsEverything) {
  start_recharge();
  const auto id = m->status().mission_id;
  wall += 5;
  command(CommandKind::kRecharge, 7);  // duplicate id
  EXPECT_EQ(m->status().mission_id, id);
  EXPECT_EQ(out.starts.size(), 1u);
  command(CommandKind::kAbort, 8);
  EXPECT_EQ(m->phase(), Phase::kAborted);
  EXPECT_EQ(out.cancels.size(), 1u);
  EXPECT_EQ(out.stops.size(), 1u);
}

// Issue 12: -1 and NaN became the config's 30 J silently, 1e308 charged until the timeout, an
// unknown kind ran as a recharge. Each is refused under the command's own id: FAILED at once,
// result "rejected", the field, value and bound in error_text, and nothing sent to any peer.
TEST_F(MissionTest, CommandsOutOfBoundsAreRejectedNamingTheField) {
  gantry();
  tx();
  struct Case {
    double energy, dmin, dmax;
    CommandKind kind;
    const char* expect;
  };
  const Case cases[] = {
      {-1.0, 0, 0, CommandKind::kRecharge, "target_energy_j = -1: expected 0 (the mission's default) or a finite value in (0, 100000] J"},
      {std::nan(""), 0, 0, CommandKind::kRecharge, "target_energy_j = nan"},
      {1e308, 0, 0, CommandKind::kCharge, "target_energy_j = 1e+308"},
      {std::numeric_limits<double>::infinity(), 0, 0, CommandKind::kAlign, "target_energy_j = inf"},
      {20.0, 0.3, 0.1, CommandKind::kRecharge, "distal_min_m/distal_max_m = 0.3, 0.1: expected min <= max"},
      {20.0, 0.1, std::nan(""), CommandKind::kRecharge, "distal_min_m/distal_max_m = 0.1, nan: expected finite values in [0, 0.5] m"},
      {20.0, 0, 0, CommandKind::kUnknown, "kind: not one of"},
  };
  std::uint64_t id = 100;
  for (const Case& k : cases) {
    Command c;
    c.command_id = ++id;
    c.kind = k.kind;
    c.target_energy_j = k.energy;
    c.distal_min_m = k.dmin;
    c.distal_max_m = k.dmax;
    const std::size_t published = out.statuses.size();
    m->on_command(c, t);
    ASSERT_GT(out.statuses.size(), published) << "the refusal is published at once";
    const Status& s = out.statuses.back();
    EXPECT_EQ(s.command_id, id);
    EXPECT_EQ(s.phase, Phase::kFailed);
    EXPECT_EQ(s.result, "rejected");
    EXPECT_NE(s.error_text.find(std::string("command refused: ") + k.expect), std::string::npos) << s.error_text;
    EXPECT_EQ(s.target_energy_j, 0.0) << "no energy target is made up";
  }
  EXPECT_TRUE(out.starts.empty()) << "no estimator run was started";
  EXPECT_TRUE(out.stops.empty());
  // 0 still means the config's target, and a valid command runs after the refusals.
  Command ok;
  ok.command_id = ++id;
  ok.kind = CommandKind::kCharge;
  m->on_command(ok, t);
  EXPECT_EQ(m->phase(), Phase::kCharging);
  EXPECT_DOUBLE_EQ(m->status().target_energy_j, 10.0);
  // While a mission runs, a bad command is refused and the running mission is untouched.
  const auto running = m->status().mission_id;
  Command bad;
  bad.command_id = ++id;
  bad.kind = CommandKind::kRecharge;
  bad.target_energy_j = -1;
  m->on_command(bad, t);
  EXPECT_EQ(m->phase(), Phase::kCharging);
  EXPECT_EQ(m->status().mission_id, running);
  // The largest allowed target is taken as given.
  Command abort;
  abort.command_id = ++id;
  abort.kind = CommandKind::kAbort;
  m->on_command(abort, t);
  Command big;
  big.command_id = ++id;
  big.kind = CommandKind::kCharge;
  big.target_energy_j = 1e5;
  m->on_command(big, t);
  EXPECT_EQ(m->phase(), Phase::kCharging);
  EXPECT_DOUBLE_EQ(m->status().target_energy_j, 1e5);
}

TEST_F(MissionTest, NewMissionAfterAFailureStartsAfresh) {
  start_recharge();
  run(cfg.actuator_silent_s + 2.0, true, false, m->status().mission_id);
  ASSERT_EQ(m->phase(), Phase::kFailed);
  // The actuator comes back (a restarted process): a new command runs normally.
  wall += 1000;
  run(0.5);
  command(CommandKind::kRecharge, 9);
  EXPECT_EQ(m->phase(), Phase::kAligning);
  EXPECT_TRUE(m->status().error_text.empty());
  EXPECT_EQ(out.starts.size(), 2u);
}

TEST_F(MissionTest, GantryFaultedAtStartGetsTheStartupAllowanceThenFails) {
  gantry(GantryPhase::kFault, 0, CommandResult::kNone, "cannot open serial port");
  estimate(RunState::kIdle, 0);
  command(CommandKind::kRecharge, 3);
  run(2.0, true, false);
  gantry(GantryPhase::kFault, 0, CommandResult::kNone, "cannot open serial port");
  m->on_tick(t);
  EXPECT_EQ(m->phase(), Phase::kAligning) << "an actuator still connecting is waited for";
  EXPECT_TRUE(out.starts.empty());
  for (double end = t + cfg.startup_wait_s; t < end; t += 0.1) {
    gantry(GantryPhase::kFault, 0, CommandResult::kNone, "cannot open serial port");
    tx();
    m->on_tick(t);
  }
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("gantry in fault at start"), std::string::npos) << m->status().error_text;
}

TEST_F(MissionTest, GantryRecoveringDuringStartupStartsTheAlignment) {
  gantry(GantryPhase::kFault, 0, CommandResult::kNone, "cannot open serial port");
  estimate(RunState::kIdle, 0);
  command(CommandKind::kRecharge, 4);
  run(1.0, true, false);
  gantry(GantryPhase::kSettled);
  m->on_tick(t);
  EXPECT_EQ(m->phase(), Phase::kAligning);
  EXPECT_EQ(out.starts.size(), 1u);
}

TEST_F(MissionTest, ActuatorStillStartingIsWaitedForThenStartsOrFails) {
  // A GRBL in bring-up reports UNKNOWN and not ready: the alignment does not start until it is ready.
  gantry(GantryPhase::kUnknown, 0, CommandResult::kNone, "", false);
  estimate(RunState::kIdle, 0);
  command(CommandKind::kRecharge, 5);
  for (double end = t + 2.0; t < end; t += 0.1) {
    gantry(GantryPhase::kUnknown, 0, CommandResult::kNone, "", false);
    tx();
    m->on_tick(t);
  }
  EXPECT_EQ(m->phase(), Phase::kAligning);
  EXPECT_TRUE(out.starts.empty()) << "alignment started against a controller still starting";
  gantry(GantryPhase::kUnknown);  // bring-up over (position not yet homed: the estimator homes it)
  m->on_tick(t);
  EXPECT_EQ(out.starts.size(), 1u);
  // Another mission against a controller that never finishes its bring-up fails after the wait.
  command(CommandKind::kAbort, 6);
  for (double end = t + 1.0; t < end; t += 0.1) m->on_tick(t);
  gantry(GantryPhase::kUnknown, 0, CommandResult::kNone, "", false);
  command(CommandKind::kRecharge, 8);
  for (double end = t + cfg.startup_wait_s + 1.0; t < end && !is_final(m->phase()); t += 0.1) {
    gantry(GantryPhase::kUnknown, 0, CommandResult::kNone, "", false);
    tx();
    m->on_tick(t);
  }
  EXPECT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("actuator not ready"), std::string::npos) << m->status().error_text;
}

TEST_F(MissionTest, AStartupHomingCycleIsLeftToTheEstimator) {
  // GRBL configured to home at start-up reports HOMING while its bring-up runs: the alignment
  // starts (the estimator waits for SETTLED within its settle timeout) instead of the mission
  // failing after its shorter start-up wait.
  gantry(GantryPhase::kHoming, 0, CommandResult::kNone, "", false);
  estimate(RunState::kIdle, 0);
  command(CommandKind::kRecharge, 9);
  m->on_tick(t);
  EXPECT_EQ(m->phase(), Phase::kAligning);
  EXPECT_EQ(out.starts.size(), 1u);
}

// The path counts only trusted positions: a controller homing from power-up reports (0, 0) and
// then the home pose; neither that jump nor poses while UNKNOWN add travel (the GRBL driver keeps
// its last known pose during a reset, and its first pose before homing is (0, 0), UNKNOWN).
TEST_F(MissionTest, PathCountsOnlyTrustedPoses) {
  auto pose = [&](GantryPhase phase, double x, double y, bool ready = true) {
    GantryObservation g;
    g.phase = phase;
    g.ready = ready;
    g.pose = {x, y};
    m->on_gantry_state(g, t);
  };
  pose(GantryPhase::kHoming, 0.0, 0.0, false);
  estimate(RunState::kIdle, 0);
  tx();
  command(CommandKind::kRecharge, 11);
  ASSERT_EQ(m->phase(), Phase::kAligning);
  const auto id = m->status().mission_id;
  estimate(RunState::kRunning, id);
  pose(GantryPhase::kUnknown, 0.0, 0.0, true);
  pose(GantryPhase::kHoming, 0.0, 0.0, true);
  pose(GantryPhase::kSettled, 0.798, 0.798);  // home, after the cycle
  EXPECT_DOUBLE_EQ(m->status().path_m, 0.0) << "the homing jump counted as travel";
  pose(GantryPhase::kMoving, 0.698, 0.798);
  pose(GantryPhase::kSettled, 0.698, 0.698);
  EXPECT_NEAR(m->status().path_m, 0.2, 1e-9);
  pose(GantryPhase::kUnknown, 0.0, 0.0);  // position lost
  pose(GantryPhase::kSettled, 0.698, 0.698);
  EXPECT_NEAR(m->status().path_m, 0.2, 1e-9) << "a lost position counted as travel";
}

TEST_F(MissionTest, ReceiverSamplesGivePowerWhenFresh) {
  start_recharge();
  estimate(RunState::kConverged, m->status().mission_id);
  m->on_receiver("node-1", 40.0, t);  // 40 V across 200 ohm = 8 W
  tx(20.0);
  tx(20.0);
  EXPECT_NEAR(m->status().received_power_w, 8.0, 1e-9);
  EXPECT_NEAR(m->status().efficiency, 0.4, 1e-9);
  m->on_receiver("node-2", 10.0, t);  // another node's sample is not ours
  tx(20.0);
  EXPECT_NEAR(m->status().received_power_w, 8.0, 1e-9);
  t += 2.0;  // stale: back to the model (here the assumed efficiency)
  tx(20.0);
  EXPECT_NEAR(m->status().received_power_w, 0.4 * 20.0, 1e-9);
}

// A node reporting every 10 s (a LoRa node) gives the charging power from its measured voltage
// for 1.5 report periods after each sample taken while charging, not only for receiver_stale_s.
TEST_F(MissionTest, ASlowNodesVoltageIsUsedForItsReportPeriod) {
  start_recharge();
  m->on_receiver("node-1", 30.0, t);  // during alignment, at another pose
  t += 10.0;
  m->on_receiver("node-1", 30.0, t);  // the node's period: 10 s
  t += 0.5;
  estimate(RunState::kConverged, m->status().mission_id);
  ASSERT_EQ(m->phase(), Phase::kCharging);
  t += 2.0;
  tx(20.0);
  EXPECT_NEAR(m->status().received_power_w, 0.4 * 20.0, 1e-9) << "a sample from before the charge was used";
  m->on_receiver("node-1", 40.0, t);  // while charging: 8 W
  t += 9.0;                           // 9 s old, older than receiver_stale_s (1 s)
  tx(20.0);
  EXPECT_NEAR(m->status().received_power_w, 8.0, 1e-9) << "the node's reading was not used within its period";
  EXPECT_NEAR(m->status().efficiency, 8.0 / 20.0, 1e-9);
  t += 7.0;  // 16 s > 1.5 periods: the reading is stale, back to the model
  tx(20.0);
  EXPECT_NEAR(m->status().received_power_w, 0.4 * 20.0, 1e-9);
}

// A recharge with a bridge configured, driven up to COLLECTING.
class MissionCollect : public ::testing::Test {
 protected:
  struct Box : FakeOutbox {
    std::vector<std::uint32_t> acks;
    void node_data_ack(const std::string&, std::uint32_t chunk, std::uint32_t) override { acks.push_back(chunk); }
  } out;
  std::unique_ptr<MissionMachine> m;
  double t = 0;
  std::int64_t ns = 0;
  std::int64_t wall = 5;

  void live() {
    GantryObservation g;
    g.phase = GantryPhase::kSettled;
    m->on_gantry_state(g, t);
    ns += 50'000'000;
    m->on_transmitter(TransmitterObservation{0.5, 40, 20, true, ns}, t);
    m->on_tick(t);
    t += 0.05;
  }
  // Starts the mission; `during_charge` runs once charging has begun (e.g. an early upload).
  void to_collecting(MissionConfig cfg, const std::function<void()>& during_charge = [] {}) {
    cfg.bridge = true;
    cfg.target_energy_j = 1.0;
    m = std::make_unique<MissionMachine>(cfg, out, ModelHooks{}, [this] { return wall; }, 1);
    EstimateObservation idle;
    m->on_estimate(idle, t);
    live();
    m->on_command(Command{1, CommandKind::kRecharge, "", 0, 0, 0, ""}, t);
    EstimateObservation conv;
    conv.mission_id = m->status().mission_id;
    conv.run_state = RunState::kConverged;
    m->on_estimate(conv, t);
    ASSERT_EQ(m->phase(), Phase::kCharging);
    during_charge();
    for (int i = 0; i < 40 && m->phase() == Phase::kCharging; ++i) live();
    ASSERT_EQ(m->phase(), Phase::kCollecting);
  }
};

TEST_F(MissionCollect, WithABridgeTheNodeDataIsCollectedAndAcked) {
  ASSERT_NO_FATAL_FAILURE(to_collecting(MissionConfig{}, [&] {
    m->on_node_data("node-1", 1, 16, 16, t);  // the node uploads as soon as it has power
    m->on_node_data("node-9", 7, 16, 16, t);  // another node's data is not this mission's
  }));
  m->on_node_data("node-1", 1, 16, 16, t);  // duplicate chunk: acked again, counted once
  m->on_node_data("node-1", 2, 4, 20, t);
  EXPECT_EQ(m->status().records_collected, 20u);
  EXPECT_EQ(out.acks, (std::vector<std::uint32_t>{1, 1, 2}));  // node-9's chunk 7 not acked
  m->on_node_status("node-1", 0, t);
  EXPECT_EQ(m->phase(), Phase::kDone);
  EXPECT_EQ(m->status().result, "aligned+charged+collected");
}

TEST_F(MissionCollect, ANodeThatKeepsItsReadingsFailsTheCollectSayingWhatArrived) {
  MissionConfig cfg;
  cfg.collect_timeout_s = 2.0;
  ASSERT_NO_FATAL_FAILURE(to_collecting(cfg));
  m->on_node_data("node-1", 1, 16, 16, t);
  // The node keeps reporting, but never frees its store (its acknowledgements are lost).
  for (int i = 0; i < 60 && m->phase() == Phase::kCollecting; ++i) {
    m->on_node_status("node-1", 20, t);
    live();
  }
  ASSERT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("collect incomplete: 20 readings still on node node-1 after 16 arrived"),
            std::string::npos)
      << m->status().error_text;
  EXPECT_EQ(m->status().result, "collect incomplete: 20 readings left on the node");
}

// Issue 12: a node or bridge frozen while collecting made the quiet link (collect_idle_s) end the
// mission DONE with 16-56 readings still on the node. DONE now needs the node's own count of 0.
TEST_F(MissionCollect, AQuietLinkEndsDoneOnlyWhenTheNodeReportsZero) {
  MissionConfig cfg;
  cfg.collect_idle_s = 1.0;
  cfg.collect_timeout_s = 30.0;
  ASSERT_NO_FATAL_FAILURE(to_collecting(cfg, [&] {
    m->on_node_data("node-1", 1, 16, 16, t);
    m->on_node_status("node-1", 0, t);  // emptied during charging (still CHARGING: no DONE yet)
  }));
  EXPECT_EQ(m->phase(), Phase::kCollecting);
  for (int i = 0; i < 40 && m->phase() == Phase::kCollecting; ++i) live();  // 2 s, past the idle
  ASSERT_EQ(m->phase(), Phase::kDone);
  EXPECT_EQ(m->status().result, "aligned+charged+collected");
  EXPECT_EQ(m->status().records_collected, 16u);
}

TEST_F(MissionCollect, ANodeStillHoldingReadingsAfterTheIdleIsNotDoneAndFailsWithCountsAtTheTimeout) {
  MissionConfig cfg;
  cfg.collect_idle_s = 1.0;
  cfg.collect_timeout_s = 4.0;
  ASSERT_NO_FATAL_FAILURE(to_collecting(cfg));
  const double collect_start = t;
  m->on_node_data("node-1", 1, 16, 16, t);
  m->on_node_data("node-1", 2, 20, 36, t);
  live();
  m->on_node_status("node-1", 20, t);  // after the last chunk: 20 readings left
  for (int i = 0; i < 40; ++i) live();   // 2 s: the idle (1 s) is long over
  ASSERT_EQ(m->phase(), Phase::kCollecting) << m->status().result;
  for (int i = 0; i < 80 && m->phase() == Phase::kCollecting; ++i) live();
  ASSERT_EQ(m->phase(), Phase::kFailed);
  EXPECT_GT(t - collect_start, cfg.collect_timeout_s);
  EXPECT_NE(m->status().error_text.find("collect incomplete: 20 readings still on node node-1 after 36 arrived"),
            std::string::npos)
      << m->status().error_text;
  EXPECT_EQ(m->status().result, "collect incomplete: 20 readings left on the node");
  EXPECT_EQ(m->status().records_collected, 36u);
  EXPECT_EQ(out.statuses.back().phase, Phase::kFailed);  // published, with the counts
  EXPECT_EQ(out.statuses.back().error_text, m->status().error_text);
}

TEST_F(MissionCollect, ANodeFrozenThenResumingWithinTheTimeoutEndsDoneWhenItReportsZero) {
  MissionConfig cfg;
  cfg.collect_idle_s = 1.0;
  cfg.collect_timeout_s = 10.0;
  ASSERT_NO_FATAL_FAILURE(to_collecting(cfg));
  m->on_node_status("node-1", 36, t);
  m->on_node_data("node-1", 1, 16, 16, t);
  // Frozen (SIGSTOP of the node or the bridge): no data and no NodeStatus for 3 s, 3x the idle.
  for (int i = 0; i < 60; ++i) live();
  ASSERT_EQ(m->phase(), Phase::kCollecting) << "a quiet link is no proof the node is empty: " << m->status().result;
  // Resumed: the rest arrives, then a status still counting what is not yet acknowledged.
  m->on_node_data("node-1", 2, 20, 36, t);
  live();
  m->on_node_status("node-1", 20, t);
  live();
  EXPECT_EQ(m->phase(), Phase::kCollecting);
  m->on_node_status("node-1", 0, t);
  ASSERT_EQ(m->phase(), Phase::kDone);
  EXPECT_EQ(m->status().result, "aligned+charged+collected");
  EXPECT_EQ(m->status().records_collected, 36u);
}

TEST_F(MissionCollect, ANodeFrozenUntilTheTimeoutFailsSayingItsLastCount) {
  MissionConfig cfg;
  cfg.collect_idle_s = 1.0;
  cfg.collect_timeout_s = 3.0;
  ASSERT_NO_FATAL_FAILURE(to_collecting(cfg));
  m->on_node_status("node-1", 36, t);
  m->on_node_data("node-1", 1, 16, 16, t);
  for (int i = 0; i < 100 && m->phase() == Phase::kCollecting; ++i) live();
  ASSERT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("collect incomplete: 36 readings still on node node-1 (its last NodeStatus"),
            std::string::npos)
      << m->status().error_text;
  EXPECT_NE(m->status().error_text.find("after 16 arrived"), std::string::npos) << m->status().error_text;
  EXPECT_NE(m->status().error_text.find("node or bridge silent?"), std::string::npos) << m->status().error_text;
}

TEST_F(MissionCollect, ANodeNeverHeardFailsTheCollectSayingNothingCame) {
  MissionConfig cfg;
  cfg.collect_timeout_s = 2.0;
  ASSERT_NO_FATAL_FAILURE(to_collecting(cfg));
  for (int i = 0; i < 60 && m->phase() == Phase::kCollecting; ++i) live();
  ASSERT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("nothing from node node-1"), std::string::npos) << m->status().error_text;
}

TEST_F(MissionCollect, ANodeThatReportsButSendsNoDataFailsSayingWhatItHolds) {
  MissionConfig cfg;
  cfg.collect_timeout_s = 2.0;
  ASSERT_NO_FATAL_FAILURE(to_collecting(cfg));
  for (int i = 0; i < 60 && m->phase() == Phase::kCollecting; ++i) {
    m->on_node_status("node-1", 81, t);
    live();
  }
  ASSERT_EQ(m->phase(), Phase::kFailed);
  EXPECT_NE(m->status().error_text.find("node node-1 reports 81 stored readings"), std::string::npos)
      << m->status().error_text;
  EXPECT_NE(m->status().error_text.find("but sent none"), std::string::npos) << m->status().error_text;
}

}  // namespace
}  // namespace ipt::mission
