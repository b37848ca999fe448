// The grbl driver (through the GantryController, as ipt-actuator uses it) against ipt-fake-grbl
// on a real pty: banner, unlock/homing, jog to SETTLED, error:N, ALARM:N, lost reply, silent
// controller, stop (jog cancel), abort (soft reset), WPos+WCO reports, settings verification.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

#include "ipt/actuator/gantry_controller.hpp"
#include "ipt/actuator/grbl_gantry.hpp"
#include "ipt/common/time.hpp"
#include "process_util.hpp"

using namespace ipt::actuator;
using ipt::test::Child;
using ipt::test::TempDir;

namespace {

struct Rig {
  TempDir dir;
  std::unique_ptr<Child> fake;
  std::unique_ptr<GrblGantry> driver;
  std::unique_ptr<GantryController> ctl;
  std::uint64_t next_id{1};

  explicit Rig(std::vector<std::string> knobs, GrblParams gp = {}, bool start = true) {
    std::vector<std::string> argv = {IPT_BIN_DIR "/ipt-fake-grbl", "--link", dir / "grbl", "--log-level", "debug"};
    if (std::find_if(knobs.begin(), knobs.end(), [](const std::string& k) { return k.rfind("time_scale", 0) == 0; }) ==
        knobs.end()) {
      knobs.push_back("time_scale=20");
    }
    for (const auto& k : knobs) {
      argv.push_back("--set");
      argv.push_back(k);
    }
    fake = std::make_unique<Child>(argv, dir / "fake.log");
    EXPECT_TRUE(ipt::test::wait_until([&] { return std::filesystem::exists(dir / "grbl"); }, 5.0))
        << "fake GRBL did not create its pty link: " << fake->log();
    gp.port = dir / "grbl";
    gp.max_speed_m_s = 0.05;
    if (gp.banner_timeout_s == GrblParams{}.banner_timeout_s) gp.banner_timeout_s = 2.0;
    driver = std::make_unique<GrblGantry>(gp);
    ControllerParams cp;
    cp.settle_dwell_s = 0.1;
    ctl = std::make_unique<GantryController>(*driver, cp);
    if (start) ctl->start(ipt::time::monotonic_s());
  }

  // Runs the controller until pred holds (true) or the timeout expires (false).
  bool run_until(const std::function<bool(const GantryStatus&)>& pred, double timeout_s) {
    return ipt::test::wait_until(
        [&] {
          ctl->update(ipt::time::monotonic_s());
          return pred(ctl->status());
        },
        timeout_s, 5);
  }
  std::uint64_t command(CommandKind kind, double x = 0, double y = 0, double speed = 0.03) {
    Command c;
    c.id = next_id++;
    c.kind = kind;
    c.x_m = x;
    c.y_m = y;
    c.speed_m_s = speed;
    ctl->handle(c, ipt::time::monotonic_s());
    return c.id;
  }
  // MOVE_TO (x, y) through one via point, at 3 cm/s.
  Command bent_move_to(double x, double y, Waypoint via) {
    Command c;
    c.id = next_id++;
    c.kind = CommandKind::kMoveTo;
    c.x_m = x;
    c.y_m = y;
    c.speed_m_s = 0.03;
    c.via = {via};
    ctl->handle(c, ipt::time::monotonic_s());
    return c;
  }
  std::string describe() const {
    const GantryStatus& s = ctl->status();
    return "phase " + std::to_string(static_cast<int>(s.phase)) + " result " +
           std::to_string(static_cast<int>(s.result)) + " cmd " + std::to_string(s.command_id) + " pose (" +
           std::to_string(s.x_m) + ", " + std::to_string(s.y_m) + ") fault " + std::to_string(s.fault_code) +
           " '" + s.fault_text + "'\nfake log:\n" + fake->log();
  }
};

auto settled = [](const GantryStatus& s) { return s.phase == Phase::kSettled; };
auto faulted = [](const GantryStatus& s) { return s.phase == Phase::kFault; };

}  // namespace

TEST(GrblDriver, BannerUnlockAndJogToSettled) {
  Rig rig({"start_x_mm=400", "start_y_mm=400"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_EQ(rig.driver->version(), "1.1h");
  EXPECT_NEAR(rig.ctl->status().x_m, 0.4, 1e-6) << rig.describe();
  EXPECT_DOUBLE_EQ(rig.driver->settings().at(130), 800.0);
  const auto id = rig.command(CommandKind::kMoveTo, 0.5, 0.3);
  EXPECT_EQ(rig.ctl->status().result, Result::kAccepted) << rig.describe();
  EXPECT_EQ(rig.ctl->status().phase, Phase::kMoving) << rig.describe();
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.phase == Phase::kSettled && s.command_id == id; }, 10.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.5, 1e-3);
  EXPECT_NEAR(rig.ctl->status().y_m, 0.3, 1e-3);
}

// A bent MOVE_TO over the real protocol: one $J= jog per leg, the second sent once GRBL reports
// Idle at the via point, SETTLED only at the target.
TEST(GrblDriver, BentMoveIsOneJogPerLeg) {
  Rig rig({"start_x_mm=400", "start_y_mm=400"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const Command c = rig.bent_move_to(0.5, 0.4, {0.45, 0.48});
  EXPECT_EQ(rig.ctl->status().result, Result::kAccepted) << rig.describe();
  double max_y = 0;
  ASSERT_TRUE(rig.run_until(
      [&](const GantryStatus& s) {
        max_y = std::max(max_y, s.y_m);
        return s.phase == Phase::kSettled && s.command_id == c.id;
      },
      15.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NEAR(max_y, 0.48, 1e-3) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.5, 1e-3);
  EXPECT_NEAR(rig.ctl->status().y_m, 0.4, 1e-3);
}

// The second leg's jog answered error:N: the command fails at the via point, the gantry is fine.
TEST(GrblDriver, RejectedSecondLegFailsTheBentMoveAtTheViaPoint) {
  Rig rig({"start_x_mm=400", "start_y_mm=400", "faults.error_on_jog=2", "faults.error_code=15"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const Command c = rig.bent_move_to(0.5, 0.4, {0.45, 0.48});
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == c.id && s.result == Result::kFailed; }, 15.0))
      << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("error:15"), std::string::npos) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.45, 1e-3) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().y_m, 0.48, 1e-3) << rig.describe();
  EXPECT_NE(rig.ctl->status().phase, Phase::kFault) << rig.describe();
}

TEST(GrblDriver, HomesOnStartupAndOnCommand) {
  GrblParams gp;
  gp.startup = "home";
  Rig rig({"homing_duration_s=2"}, gp);
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.0, 1e-6);
  EXPECT_NEAR(rig.ctl->status().y_m, 0.0, 1e-6);
  const auto move = rig.command(CommandKind::kMoveTo, 0.1, 0.1);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == move && s.result == Result::kCompleted; }, 10.0))
      << rig.describe();
  const auto home = rig.command(CommandKind::kHome);
  EXPECT_EQ(rig.ctl->status().phase, Phase::kHoming) << rig.describe();
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == home && s.phase == Phase::kSettled; }, 10.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted);
  EXPECT_NEAR(rig.ctl->status().x_m, 0.0, 1e-6);
}

TEST(GrblDriver, NoBannerIsAFault) {
  GrblParams gp;
  gp.banner_timeout_s = 0.5;
  Rig rig({"banner_delay_s=5"}, gp);
  const double t0 = ipt::time::monotonic_s();
  ASSERT_TRUE(rig.run_until(faulted, 3.0)) << rig.describe();
  EXPECT_LT(ipt::time::monotonic_s() - t0, 2.0);
  EXPECT_NE(rig.ctl->status().fault_text.find("no GRBL banner"), std::string::npos) << rig.describe();
  EXPECT_FALSE(rig.ctl->status().ready) << "a faulted controller is not ready";
}

TEST(GrblDriver, NotReadyUntilTheBringUpIsOver) {
  // The banner comes 1 s late: until it and the unlock are through, the controller says "not
  // ready" (the estimator and mission wait for it), and a move is refused as bring-up in progress.
  Rig rig({"banner_delay_s=1", "start_x_mm=400", "start_y_mm=400"});
  rig.ctl->update(ipt::time::monotonic_s());
  EXPECT_FALSE(rig.ctl->status().ready) << rig.describe();
  rig.command(CommandKind::kMoveTo, 0.5, 0.3);
  EXPECT_EQ(rig.ctl->status().result, Result::kRefused) << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("bring-up"), std::string::npos) << rig.describe();
  ASSERT_TRUE(rig.run_until([](const GantryStatus& s) { return s.ready; }, 5.0)) << rig.describe();
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_TRUE(rig.ctl->status().ready);
}

TEST(GrblDriver, ErrorReplyFailsTheMoveOnly) {
  Rig rig({"faults.error_on_jog=1", "faults.error_code=15"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const auto bad = rig.command(CommandKind::kMoveTo, 0.5, 0.5);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == bad && s.result == Result::kFailed; }, 5.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().fault_code, 15);
  EXPECT_NE(rig.ctl->status().fault_text.find("error:15"), std::string::npos) << rig.describe();
  EXPECT_EQ(rig.ctl->status().phase, Phase::kSettled) << rig.describe();
  const auto good = rig.command(CommandKind::kMoveTo, 0.45, 0.45);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == good && s.result == Result::kCompleted; }, 10.0))
      << rig.describe();
}

TEST(GrblDriver, AlarmBecomesFaultAndResetRecovers) {
  Rig rig({"faults.alarm_on_jog=1", "faults.alarm_code=1"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const auto id = rig.command(CommandKind::kMoveTo, 0.6, 0.6);
  ASSERT_TRUE(rig.run_until(faulted, 10.0)) << rig.describe();
  const GantryStatus s = rig.ctl->status();
  EXPECT_EQ(s.command_id, id);
  EXPECT_EQ(s.result, Result::kFailed);
  EXPECT_EQ(s.fault_code, 1);
  EXPECT_NE(s.fault_text.find("ALARM:1"), std::string::npos) << rig.describe();
  EXPECT_NE(s.fault_text.find("Hard limit"), std::string::npos) << rig.describe();
  // Faulted: moves are refused with the reason, never executed.
  const auto refused = rig.command(CommandKind::kMoveTo, 0.1, 0.1);
  EXPECT_EQ(rig.ctl->status().command_id, refused);
  EXPECT_EQ(rig.ctl->status().result, Result::kRefused) << rig.describe();
  const auto reset = rig.command(CommandKind::kReset);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& st) { return st.command_id == reset && st.phase == Phase::kSettled; }, 5.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted);
  const auto again = rig.command(CommandKind::kMoveTo, 0.3, 0.3);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& st) { return st.command_id == again && st.result == Result::kCompleted; }, 10.0))
      << rig.describe();
}

TEST(GrblDriver, LostReplyTimesOutIntoFault) {
  GrblParams gp;
  gp.reply_timeout_s = 0.5;
  Rig rig({"faults.drop_ok_on_jog=1"}, gp);
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const double t0 = ipt::time::monotonic_s();
  rig.command(CommandKind::kMoveTo, 0.41, 0.41);
  ASSERT_TRUE(rig.run_until(faulted, 3.0)) << rig.describe();
  EXPECT_LT(ipt::time::monotonic_s() - t0, 1.5);
  EXPECT_NE(rig.ctl->status().fault_text.find("lost reply"), std::string::npos) << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kFailed);
}

TEST(GrblDriver, SilentControllerTimesOutIntoFault) {
  GrblParams gp;
  gp.status_timeout_s = 0.5;
  Rig rig({"faults.silent_after_s=1.0"}, gp);
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  ASSERT_TRUE(rig.run_until(faulted, 4.0)) << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("no status report"), std::string::npos) << rig.describe();
}

TEST(GrblDriver, StopCancelsTheJog) {
  Rig rig({"time_scale=1"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const auto move = rig.command(CommandKind::kMoveTo, 0.4, 0.6, 0.03);  // 200 mm at 30 mm/s: ~7 s
  ASSERT_TRUE(rig.run_until([](const GantryStatus& s) { return s.y_m > 0.41; }, 3.0)) << rig.describe();
  const auto stop = rig.command(CommandKind::kStop);
  ASSERT_TRUE(rig.run_until(settled, 3.0)) << rig.describe();
  EXPECT_EQ(rig.ctl->status().command_id, stop);
  EXPECT_EQ(rig.ctl->status().result, Result::kCancelled) << rig.describe();
  EXPECT_LT(rig.ctl->status().y_m, 0.55) << "stopped at the target: the stop did nothing";
  (void)move;
}

TEST(GrblDriver, SoftResetInMotionRecovers) {
  Rig rig({"time_scale=1"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  rig.command(CommandKind::kMoveTo, 0.4, 0.6, 0.03);
  ASSERT_TRUE(rig.run_until([](const GantryStatus& s) { return s.y_m > 0.405; }, 3.0)) << rig.describe();
  const auto reset = rig.command(CommandKind::kReset);  // 0x18: GRBL answers ALARM:3 + banner
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == reset && s.phase == Phase::kSettled; }, 5.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_LT(rig.ctl->status().y_m, 0.55);
}

TEST(GrblDriver, WposWithWcoAndShuffledFields) {
  Rig rig({"report_wpos=true", "wco_x_mm=10", "wco_y_mm=-20", "fs_first=true"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const auto id = rig.command(CommandKind::kMoveTo, 0.2, 0.7);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == id && s.phase == Phase::kSettled; }, 10.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.2, 1e-3);
  EXPECT_NEAR(rig.ctl->status().y_m, 0.7, 1e-3);
}

TEST(GrblDriver, TravelSettingsShorterThanWorkspaceAreAFault) {
  Rig rig({"max_travel_x_mm=500"});
  ASSERT_TRUE(rig.run_until(faulted, 5.0)) << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("$130"), std::string::npos) << rig.describe();
}

TEST(GrblDriver, MissingPortIsAFaultNotACrash) {
  GrblParams gp;
  gp.port = "/nonexistent/tty-ipt";
  GrblGantry d(gp);
  d.start(ipt::time::monotonic_s());
  const DriverStatus s = d.update(ipt::time::monotonic_s());
  EXPECT_EQ(s.phase, DriverPhase::kFault);
  EXPECT_NE(s.fault_text.find("/nonexistent/tty-ipt"), std::string::npos) << s.fault_text;
}

TEST(GrblDriver, ReconnectsWhenThePortAppearsAndAfterAControllerRestart) {
  TempDir dir;
  GrblParams gp;
  gp.port = dir / "grbl";
  gp.reconnect_period_s = 0.2;
  GrblGantry driver(gp);
  ControllerParams cp;
  cp.settle_dwell_s = 0.05;
  GantryController ctl(driver, cp);
  ctl.start(ipt::time::monotonic_s());  // the fake is not there yet (launch order)
  auto run_until = [&](const std::function<bool(const GantryStatus&)>& pred, double timeout_s) {
    return ipt::test::wait_until([&] {
      ctl.update(ipt::time::monotonic_s());
      return pred(ctl.status());
    }, timeout_s, 5);
  };
  EXPECT_EQ(ctl.status().phase, Phase::kFault);
  EXPECT_NE(ctl.status().fault_text.find("cannot open"), std::string::npos) << ctl.status().fault_text;
  const std::vector<std::string> argv = {IPT_BIN_DIR "/ipt-fake-grbl", "--link", dir / "grbl", "--set", "time_scale=20"};
  {
    Child fake(argv, dir / "fake1.log");
    ASSERT_TRUE(run_until(settled, 5.0)) << ctl.status().fault_text << "\n" << fake.log();
    EXPECT_TRUE(ctl.status().fault_text.empty()) << ctl.status().fault_text;
  }  // the controller "loses power": the pty hangs up
  ASSERT_TRUE(run_until(faulted, 3.0)) << ctl.status().fault_text;
  Child fake2(argv, dir / "fake2.log");
  ASSERT_TRUE(run_until(settled, 5.0)) << ctl.status().fault_text << "\n" << fake2.log();
  Command c{1, CommandKind::kMoveTo, 0.45, 0.45, 0.03, {}};
  ctl.handle(c, ipt::time::monotonic_s());
  ASSERT_TRUE(run_until([](const GantryStatus& s) { return s.command_id == 1 && s.result == Result::kCompleted; }, 10.0))
      << ctl.status().fault_text;
}

TEST(GrblDriver, IdleReportBeforeTheJogStartsIsNotTheEnd) {
  // A real GRBL may answer the first '?' after a jog's ok with Idle (the cycle has not started).
  Rig rig({"jog_start_delay_s=0.15"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  for (int i = 0; i < 3; ++i) {
    const double y = 0.45 + 0.05 * i;
    const auto id = rig.command(CommandKind::kMoveTo, 0.4, y);
    ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == id && s.phase == Phase::kSettled; }, 10.0))
        << rig.describe();
    EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
    EXPECT_NEAR(rig.ctl->status().y_m, y, 1e-3);
  }
}

TEST(GrblDriver, PathFileNamesThePtyDevice) {
  TempDir dir;
  Child fake({IPT_BIN_DIR "/ipt-fake-grbl", "--path-file", dir / "port"}, dir / "fake.log");
  ASSERT_TRUE(ipt::test::wait_until([&] { return std::filesystem::exists(dir / "port"); }, 5.0)) << fake.log();
  std::string path = ipt::test::read_file(dir / "port");
  while (!path.empty() && (path.back() == '\n' || path.back() == '\r')) path.pop_back();
  EXPECT_EQ(path.rfind("/dev/pts/", 0), 0u) << path;
  GrblParams gp;
  gp.port = path;
  GrblGantry driver(gp);
  driver.start(ipt::time::monotonic_s());
  ASSERT_TRUE(ipt::test::wait_until([&] { return driver.update(ipt::time::monotonic_s()).phase == DriverPhase::kIdle; }, 5.0))
      << driver.update(ipt::time::monotonic_s()).fault_text << "\n" << fake.log();
}
