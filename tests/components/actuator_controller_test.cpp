// The GantryController over the sim twin, in simulated wall time: workspace refusal (never
// clamped), duplicates, settle dwell, stop, and each failure knob.
#include <gtest/gtest.h>

#include <cmath>

#include "ipt/actuator/gantry_controller.hpp"
#include "ipt/actuator/sim_gantry.hpp"

using namespace ipt::actuator;

namespace {

struct SimRig {
  SimGantry sim;
  GantryController ctl;
  double t{100.0};
  std::uint64_t next_id{1};
  SimRig(SimGantryParams sp = {}, ControllerParams cp = {}) : sim(sp), ctl(sim, cp) { ctl.start(t); }
  std::uint64_t cmd(CommandKind k, double x = 0, double y = 0, double speed = 0) {
    Command c{next_id++, k, x, y, speed, {}};
    ctl.handle(c, t);
    return c.id;
  }
  // Advances simulated time in 10 ms steps until pred or `max_s` elapsed.
  bool run(const std::function<bool(const GantryStatus&)>& pred, double max_s) {
    for (double end = t + max_s; t < end; t += 0.01) {
      ctl.update(t);
      if (pred(ctl.status())) return true;
    }
    return false;
  }
};

SimGantryParams fast() {
  SimGantryParams p;
  p.speed_up = 10.0;
  return p;
}

}  // namespace

TEST(ActuatorController, MoveCompletesOnlyAfterSettleDwell) {
  ControllerParams cp;
  cp.settle_dwell_s = 0.5;
  SimRig r(fast(), cp);
  EXPECT_EQ(r.ctl.status().phase, Phase::kSettled);
  const auto id = r.cmd(CommandKind::kMoveTo, 0.5, 0.4);
  EXPECT_EQ(r.ctl.status().result, Result::kAccepted);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.speed_m_s == 0 && s.x_m > 0.4999; }, 10.0));
  const double stopped_t = r.t;
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.phase == Phase::kSettled; }, 5.0));
  EXPECT_GE(r.t - stopped_t, 0.49) << "SETTLED before the dwell elapsed";
  EXPECT_EQ(r.ctl.status().command_id, id);
  EXPECT_EQ(r.ctl.status().result, Result::kCompleted);
  EXPECT_NEAR(r.ctl.status().x_m, 0.5, 1e-9);
}

// A bent MOVE_TO: the gantry passes through the via point without settling there, and settles
// (COMPLETED) only at the target.
TEST(ActuatorController, BentMoveGoesThroughItsViaPointAndSettlesOnlyAtTheTarget) {
  ControllerParams cp;
  cp.settle_dwell_s = 0.3;
  SimRig r(fast(), cp);  // starts at (0.4, 0.4)
  Command c{r.next_id++, CommandKind::kMoveTo, 0.6, 0.4, 0, {{0.5, 0.55}}};
  r.ctl.handle(c, r.t);
  EXPECT_EQ(r.ctl.status().result, Result::kAccepted) << r.ctl.status().fault_text;
  double closest_to_via = 1.0, max_y = 0.0;
  // The first SETTLED ends the run: it must be at the target (none at the via point).
  ASSERT_TRUE(r.run(
      [&](const GantryStatus& s) {
        closest_to_via = std::min(closest_to_via, std::hypot(s.x_m - 0.5, s.y_m - 0.55));
        max_y = std::max(max_y, s.y_m);
        return s.phase == Phase::kSettled;
      },
      20.0));
  EXPECT_LT(closest_to_via, 1e-3) << "never passed through the via point";
  EXPECT_NEAR(max_y, 0.55, 1e-3);
  EXPECT_EQ(r.ctl.status().command_id, c.id);
  EXPECT_EQ(r.ctl.status().result, Result::kCompleted) << r.ctl.status().fault_text;
  EXPECT_NEAR(r.ctl.status().x_m, 0.6, 1e-9);
  EXPECT_NEAR(r.ctl.status().y_m, 0.4, 1e-9);
}

TEST(ActuatorController, ViaOutsideTheWorkspaceRefusesTheWholeMove) {
  SimRig r(fast());
  Command c{r.next_id++, CommandKind::kMoveTo, 0.5, 0.5, 0, {{0.45, 0.45}, {0.9, 0.5}}};
  r.ctl.handle(c, r.t);
  EXPECT_EQ(r.ctl.status().result, Result::kRefused);
  EXPECT_NE(r.ctl.status().fault_text.find("via point 2"), std::string::npos) << r.ctl.status().fault_text;
  r.run([](const GantryStatus&) { return false; }, 0.2);
  EXPECT_NEAR(r.ctl.status().x_m, 0.4, 1e-12) << "the gantry moved after a refused command";
  Command many{r.next_id++, CommandKind::kMoveTo, 0.5, 0.5, 0, std::vector<Waypoint>(kMaxVia + 1, Waypoint{0.4, 0.5})};
  r.ctl.handle(many, r.t);
  EXPECT_EQ(r.ctl.status().result, Result::kRefused);
  EXPECT_NE(r.ctl.status().fault_text.find("at most"), std::string::npos) << r.ctl.status().fault_text;
}

TEST(ActuatorController, StopDuringTheFirstLegCancelsTheRest) {
  SimRig r(fast());
  Command c{r.next_id++, CommandKind::kMoveTo, 0.6, 0.4, 0, {{0.4, 0.7}}};
  r.ctl.handle(c, r.t);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.y_m > 0.5; }, 10.0));
  const auto stop = r.cmd(CommandKind::kStop);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.phase == Phase::kSettled; }, 5.0));
  EXPECT_EQ(r.ctl.status().command_id, stop);
  EXPECT_EQ(r.ctl.status().result, Result::kCancelled);
  const double y = r.ctl.status().y_m, x = r.ctl.status().x_m;
  r.run([](const GantryStatus&) { return false; }, 2.0);
  EXPECT_NEAR(r.ctl.status().x_m, x, 1e-12) << "went on to the next leg after STOP";
  EXPECT_NEAR(r.ctl.status().y_m, y, 1e-12);
}

// A fault on the first leg ends the bent move; after RESET and HOME, a new straight move goes
// to its own target, not on to the old one's remaining leg.
TEST(ActuatorController, FaultOnTheFirstLegLeavesNoLegBehind) {
  SimGantryParams sp = fast();
  sp.stall_at_move = 1;
  SimRig r(sp);
  Command c{r.next_id++, CommandKind::kMoveTo, 0.6, 0.4, 0, {{0.4, 0.7}}};
  r.ctl.handle(c, r.t);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.phase == Phase::kFault; }, 10.0));
  EXPECT_EQ(r.ctl.status().command_id, c.id);
  EXPECT_EQ(r.ctl.status().result, Result::kFailed);
  r.cmd(CommandKind::kReset);
  r.run([](const GantryStatus& s) { return s.phase != Phase::kFault; }, 2.0);
  r.cmd(CommandKind::kHome);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.phase == Phase::kSettled; }, 10.0));
  const auto id = r.cmd(CommandKind::kMoveTo, 0.2, 0.1);
  double max_y = 0;
  ASSERT_TRUE(r.run(
      [&](const GantryStatus& s) {
        max_y = std::max(max_y, s.y_m);
        return s.phase == Phase::kSettled && s.command_id == id;
      },
      10.0));
  EXPECT_EQ(r.ctl.status().result, Result::kCompleted) << r.ctl.status().fault_text;
  EXPECT_LT(max_y, 0.1 + 1e-9) << "went towards the old move's legs";
  EXPECT_NEAR(r.ctl.status().x_m, 0.2, 1e-9);
}

TEST(ActuatorController, OutsideWorkspaceIsRefusedNeverClamped) {
  SimRig r(fast());
  for (auto [x, y] : {std::pair{0.9, 0.4}, {-0.01, 0.4}, {0.4, 0.81}}) {
    const auto id = r.cmd(CommandKind::kMoveTo, x, y);
    EXPECT_EQ(r.ctl.status().command_id, id);
    EXPECT_EQ(r.ctl.status().result, Result::kRefused) << x << "," << y;
    EXPECT_NE(r.ctl.status().fault_text.find("outside workspace"), std::string::npos) << r.ctl.status().fault_text;
    r.run([](const GantryStatus&) { return false; }, 0.2);
    EXPECT_NEAR(r.ctl.status().x_m, 0.4, 1e-12) << "the gantry moved after a refused command";
    EXPECT_NEAR(r.ctl.status().y_m, 0.4, 1e-12);
  }
  const auto fast_id = r.cmd(CommandKind::kMoveTo, 0.5, 0.5, 0.5);
  EXPECT_EQ(r.ctl.status().command_id, fast_id);
  EXPECT_EQ(r.ctl.status().result, Result::kRefused);
}

TEST(ActuatorController, DuplicateCommandIsIgnored) {
  SimRig r(fast());
  Command c{7, CommandKind::kMoveTo, 0.45, 0.45, 0, {}};
  r.ctl.handle(c, r.t);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.result == Result::kCompleted; }, 10.0));
  // The same id again (a retry whose answer was lost), even with another target: nothing moves.
  Command dup{7, CommandKind::kMoveTo, 0.1, 0.1, 0, {}};
  EXPECT_TRUE(r.ctl.handle(dup, r.t));  // asks for a re-publish
  r.run([](const GantryStatus&) { return false; }, 1.0);
  EXPECT_EQ(r.ctl.status().command_id, 7u);
  EXPECT_EQ(r.ctl.status().result, Result::kCompleted);
  EXPECT_NEAR(r.ctl.status().x_m, 0.45, 1e-9);
}

TEST(ActuatorController, BusyMoveIsRefusedAndStopCancels) {
  SimRig r(fast());
  r.cmd(CommandKind::kMoveTo, 0.8, 0.8);
  r.run([](const GantryStatus&) { return false; }, 0.3);
  const auto busy = r.cmd(CommandKind::kMoveTo, 0.1, 0.1);
  EXPECT_EQ(r.ctl.status().command_id, busy);
  EXPECT_EQ(r.ctl.status().result, Result::kRefused);
  EXPECT_EQ(r.ctl.status().phase, Phase::kMoving);
  const auto stop = r.cmd(CommandKind::kStop);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.phase == Phase::kSettled; }, 5.0));
  EXPECT_EQ(r.ctl.status().command_id, stop);
  EXPECT_EQ(r.ctl.status().result, Result::kCancelled);
  EXPECT_LT(r.ctl.status().x_m, 0.79);
}

TEST(ActuatorController, StallKnobFailsTheMoveWithFault) {
  SimGantryParams p = fast();
  p.stall_at_move = 2;
  SimRig r(p);
  r.cmd(CommandKind::kMoveTo, 0.5, 0.5);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.result == Result::kCompleted; }, 10.0));
  const auto id = r.cmd(CommandKind::kMoveTo, 0.2, 0.2);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.phase == Phase::kFault; }, 10.0));
  EXPECT_EQ(r.ctl.status().command_id, id);
  EXPECT_EQ(r.ctl.status().result, Result::kFailed);
  EXPECT_NE(r.ctl.status().fault_text.find("stall"), std::string::npos) << r.ctl.status().fault_text;
  const auto refused = r.cmd(CommandKind::kMoveTo, 0.3, 0.3);
  EXPECT_EQ(r.ctl.status().command_id, refused);
  EXPECT_EQ(r.ctl.status().result, Result::kRefused);
  r.cmd(CommandKind::kReset);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.phase != Phase::kFault; }, 2.0));
}

TEST(ActuatorController, StallProbabilityIsSeeded) {
  auto stalls = [](std::uint64_t seed) {
    SimGantryParams p = fast();
    p.stall_probability = 0.5;
    p.seed = seed;
    SimRig r(p);
    std::string pattern;
    for (int i = 0; i < 8; ++i) {
      r.cmd(CommandKind::kMoveTo, i % 2 ? 0.3 : 0.5, 0.4);
      r.run([](const GantryStatus& s) { return s.phase == Phase::kSettled || s.phase == Phase::kFault; }, 10.0);
      pattern += r.ctl.status().phase == Phase::kFault ? 'S' : '.';
      if (r.ctl.status().phase == Phase::kFault) {
        r.cmd(CommandKind::kReset);
        r.cmd(CommandKind::kHome);
        r.run([](const GantryStatus& s) { return s.phase == Phase::kSettled; }, 10.0);
      }
    }
    return pattern;
  };
  EXPECT_EQ(stalls(42), stalls(42));
  EXPECT_NE(stalls(42).find('S'), std::string::npos);
}

TEST(ActuatorController, RefuseMovesKnob) {
  SimGantryParams p = fast();
  p.refuse_moves = true;
  SimRig r(p);
  r.cmd(CommandKind::kMoveTo, 0.5, 0.5);
  EXPECT_EQ(r.ctl.status().result, Result::kRefused);
  EXPECT_NE(r.ctl.status().fault_text.find("refuse"), std::string::npos) << r.ctl.status().fault_text;
}

TEST(ActuatorController, LosePositionKnobNeedsHome) {
  SimGantryParams p = fast();
  p.lose_position_at_move = 1;
  SimRig r(p);
  r.cmd(CommandKind::kMoveTo, 0.5, 0.5);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.phase == Phase::kUnknown; }, 10.0));
  EXPECT_EQ(r.ctl.status().result, Result::kFailed);
  r.cmd(CommandKind::kMoveTo, 0.3, 0.3);
  EXPECT_EQ(r.ctl.status().result, Result::kRefused);
  const auto home = r.cmd(CommandKind::kHome);
  ASSERT_TRUE(r.run([](const GantryStatus& s) { return s.phase == Phase::kSettled; }, 10.0));
  EXPECT_EQ(r.ctl.status().command_id, home);
  EXPECT_EQ(r.ctl.status().result, Result::kCompleted);
  EXPECT_NEAR(r.ctl.status().x_m, 0.0, 1e-12);
}

TEST(ActuatorController, SilentKnob) {
  SimGantryParams p = fast();
  p.silent_after_s = 1.0;
  SimRig r(p);
  EXPECT_TRUE(r.ctl.responsive());
  r.run([](const GantryStatus&) { return false; }, 1.5);
  EXPECT_FALSE(r.ctl.responsive());
}
