// The grbl driver (through the GantryController, as ipt-actuator uses it) against ipt-fake-grbl
// on a real pty: banner, homing, jog to SETTLED, error:N, ALARM:N, lost reply, silent controller,
// stop (jog cancel), abort (soft reset), WPos+WCO reports, settings verification, and the points
// where a real GRBL 1.1h differs from a naive host (docs/components-drivers.md, "GRBL"): homing
// without status reports (limits.c), the negative / $23-mapped machine frame (limits.c, system.c),
// G53 jogs under a work offset (gcode.c), alarms followed by GRBL's own reset (protocol.c), $13
// inches (print.c), no (0, 0) pose during a reset, the DTR reset on opening the port (main.c).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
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
    auto has = [&](const char* key) {
      return std::find_if(knobs.begin(), knobs.end(), [&](const std::string& k) { return k.rfind(key, 0) == 0; }) != knobs.end();
    };
    // Fast defaults: 20x machine time, a short bootloader, a quick homing cycle.
    if (!has("time_scale")) knobs.push_back("time_scale=20");
    if (!has("boot_delay_s")) knobs.push_back("boot_delay_s=0.2");
    if (!has("homing_seek_mm_min")) knobs.push_back("homing_seek_mm_min=20000");
    if (!has("homing_feed_mm_min")) knobs.push_back("homing_feed_mm_min=2000");
    if (!has("homing_debounce_ms")) knobs.push_back("homing_debounce_ms=20");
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
    if (gp.boot_wait_s == GrblParams{}.boot_wait_s) gp.boot_wait_s = 1.0;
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
  // The fake's last logged physical position (mm from the min-end switches).
  std::pair<double, double> physical_mm() const {
    const std::string log = fake->log();
    const std::size_t at = log.rfind("physical (");
    if (at == std::string::npos) return {-1, -1};
    double x = -1, y = -1;
    std::sscanf(log.c_str() + at, "physical (%lf, %lf)", &x, &y);
    return {x, y};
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

// $23=0: every axis homes towards its max-end switch, GRBL sets MPos -pulloff there (limits.c)
// and the machine space is [-800, 0] (system.c): the driver maps it onto the gantry's [0, 0.8] m,
// so home is (0.798, 0.798) m and a jog to gantry (0.5, 0.3) is G53 (-300, -500), physically
// 500 / 300 mm from the min-end switches. With $20=1 (the fake's default) a positive target would
// get error:15.
TEST(GrblDriver, HomesAndJogsInTheNegativeMachineFrame) {
  Rig rig({"start_x_mm=400", "start_y_mm=400"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_EQ(rig.driver->version(), "1.1h");
  EXPECT_DOUBLE_EQ(rig.driver->settings().at(130), 800.0);
  EXPECT_DOUBLE_EQ(rig.driver->settings().at(20), 1.0);
  EXPECT_DOUBLE_EQ(rig.driver->offset_x_mm(), 800.0);
  EXPECT_NEAR(rig.ctl->status().x_m, 0.798, 1e-6) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().y_m, 0.798, 1e-6) << rig.describe();
  const auto id = rig.command(CommandKind::kMoveTo, 0.5, 0.3);
  EXPECT_EQ(rig.ctl->status().result, Result::kAccepted) << rig.describe();
  EXPECT_EQ(rig.ctl->status().phase, Phase::kMoving) << rig.describe();
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.phase == Phase::kSettled && s.command_id == id; }, 10.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.5, 1e-3);
  EXPECT_NEAR(rig.ctl->status().y_m, 0.3, 1e-3);
  EXPECT_NE(rig.fake->log().find("MPos (-300.000, -500.000) mm, physical (500.000, 300.000)"), std::string::npos)
      << rig.fake->log();
  // The gantry's corners are reachable under soft limits.
  for (auto [x, y] : {std::pair{0.0, 0.0}, std::pair{0.8, 0.8}}) {
    const auto c = rig.command(CommandKind::kMoveTo, x, y);
    ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == c && s.phase == Phase::kSettled; }, 10.0))
        << rig.describe();
    EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  }
}

// $23=3: x and y home towards their min ends, GRBL sets MPos -800 + pulloff (limits.c): home is
// gantry (0.002, 0.002) m, the same physical corner as the sim twin's home.
TEST(GrblDriver, DirectionMaskHomesToTheGantryOrigin) {
  Rig rig({"homing_dir_mask=3"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.002, 1e-6) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().y_m, 0.002, 1e-6) << rig.describe();
  const auto id = rig.command(CommandKind::kMoveTo, 0.6, 0.2);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == id && s.phase == Phase::kSettled; }, 10.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NEAR(rig.physical_mm().first, 600.0, 1e-3) << rig.fake->log();
  EXPECT_NEAR(rig.physical_mm().second, 200.0, 1e-3) << rig.fake->log();
}

// HOMING_FORCE_SET_ORIGIN (build option, [OPT:Z] in $I): homing sets MPos 0 and a $23-set axis
// has the space [0, 800] (system.c): offset 0 for x, 800 for y.
TEST(GrblDriver, ForceSetOriginBuildIsReadFromDollarI) {
  Rig rig({"force_set_origin=true", "homing_dir_mask=1"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_DOUBLE_EQ(rig.driver->offset_x_mm(), 0.0);
  EXPECT_DOUBLE_EQ(rig.driver->offset_y_mm(), 800.0);
  EXPECT_NEAR(rig.ctl->status().x_m, 0.0, 1e-6) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().y_m, 0.8, 1e-6) << rig.describe();
  const auto id = rig.command(CommandKind::kMoveTo, 0.6, 0.2);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == id && s.phase == Phase::kSettled; }, 10.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NEAR(rig.physical_mm().first, 602.0, 1e-3) << "x origin is the pulled-off point 2 mm from the switch";
  EXPECT_NEAR(rig.physical_mm().second, 198.0, 1e-3) << rig.fake->log();
}

// limits.c: GRBL sends no status report during the homing cycle. The cycle here takes ~1.5 s of
// wall time, 5x the status timeout: the driver neither polls nor times out while $H is pending.
TEST(GrblDriver, HomingIsSilentLongerThanTheStatusTimeout) {
  GrblParams gp;
  gp.status_timeout_s = 0.3;
  Rig rig({"homing_seek_mm_min=1500", "homing_feed_mm_min=100", "homing_debounce_ms=250"}, gp);
  const double t0 = ipt::time::monotonic_s();
  ASSERT_TRUE(rig.run_until([](const GantryStatus& s) { return s.phase == Phase::kHoming; }, 3.0)) << rig.describe();
  const double homing_from = ipt::time::monotonic_s();
  ASSERT_TRUE(rig.run_until([](const GantryStatus& s) { return s.phase != Phase::kHoming; }, 10.0)) << rig.describe();
  EXPECT_GT(ipt::time::monotonic_s() - homing_from, 1.0) << "the cycle was not silent for long";
  ASSERT_TRUE(rig.run_until(settled, 3.0)) << rig.describe();
  EXPECT_LT(ipt::time::monotonic_s() - t0, 10.0);
  // The $H timeout covers GRBL's own worst case: 1.5 x 800 mm at 1500 mm/min alone is 48 s.
  EXPECT_GT(rig.driver->homing_timeout_s(), 60.0);
}

// limits.c: without a Z limit switch the Z-first cycle fails with ALARM:9, then $H answers ok and
// GRBL resets itself (banner): the fault keeps ALARM:9 and its text (not "reset unexpectedly").
TEST(GrblDriver, HomingAlarmIsKeptThroughGrblsOwnReset) {
  Rig rig({"z_limit_switch=false", "max_travel_z_mm=20", "start_z_mm=10"});
  ASSERT_TRUE(rig.run_until(faulted, 5.0)) << rig.describe();
  // Let the ok and the banner arrive and be handled.
  rig.run_until([](const GantryStatus&) { return false; }, 0.5);
  EXPECT_NE(rig.fake->log().find("state Alarm"), std::string::npos);
  EXPECT_EQ(rig.ctl->status().fault_code, 9) << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("ALARM:9"), std::string::npos) << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("limit switch"), std::string::npos) << rig.describe();
}

TEST(GrblDriver, StartupHomeWithHomingDisabledNamesTheSetting) {
  Rig rig({"homing_enabled=false", "soft_limits=false"});
  ASSERT_TRUE(rig.run_until(faulted, 5.0)) << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("$22=0"), std::string::npos) << rig.describe();
}

// main.c: MPos is 0 at every power-up wherever the gantry stands. startup unlock does not trust it:
// MOVE_TO is refused until HOME; a stated pose with $20=1 is refused naming $20.
TEST(GrblDriver, UnlockLeavesThePositionUnknownUntilHome) {
  GrblParams gp;
  gp.startup = "unlock";
  Rig rig({}, gp);
  ASSERT_TRUE(rig.run_until([](const GantryStatus& s) { return s.ready; }, 5.0)) << rig.describe();
  rig.run_until([](const GantryStatus&) { return false; }, 0.3);
  EXPECT_EQ(rig.ctl->status().phase, Phase::kUnknown) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.0, 1e-9) << "MPos 0 (gantry 0.8) is not published as the pose";
  rig.command(CommandKind::kMoveTo, 0.5, 0.5);
  EXPECT_EQ(rig.ctl->status().result, Result::kRefused) << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("HOME first"), std::string::npos) << rig.describe();
  const auto home = rig.command(CommandKind::kHome);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == home && s.phase == Phase::kSettled; }, 5.0))
      << rig.describe();
  const auto move = rig.command(CommandKind::kMoveTo, 0.5, 0.5);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == move && s.result == Result::kCompleted; }, 10.0))
      << rig.describe();
}

TEST(GrblDriver, StatedUnlockPoseNeedsSoftLimitsOffAndIsThenTrusted) {
  GrblParams gp;
  gp.startup = "unlock";
  gp.unlock_x_m = 0.4;
  gp.unlock_y_m = 0.4;
  {
    Rig rig({}, gp);
    ASSERT_TRUE(rig.run_until(faulted, 5.0)) << rig.describe();
    EXPECT_NE(rig.ctl->status().fault_text.find("$20=1"), std::string::npos) << rig.describe();
  }
  Rig rig({"soft_limits=false", "start_x_mm=400", "start_y_mm=400"}, gp);
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.4, 1e-6) << rig.describe();
  const auto move = rig.command(CommandKind::kMoveTo, 0.5, 0.3);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == move && s.result == Result::kCompleted; }, 10.0))
      << rig.describe();
  EXPECT_NEAR(rig.physical_mm().first, 500.0, 1e-3) << rig.fake->log();
  EXPECT_NEAR(rig.physical_mm().second, 300.0, 1e-3) << rig.fake->log();
}

// print.c: with $13=1 GRBL reports inches; the driver converts (jogs stay G21 mm).
TEST(GrblDriver, InchReportsAreConverted) {
  Rig rig({"report_inches=true", "homing_dir_mask=3"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.002, 1e-5) << rig.describe();
  const auto id = rig.command(CommandKind::kMoveTo, 0.5, 0.3);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == id && s.phase == Phase::kSettled; }, 10.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.5, 1e-4);
  EXPECT_NEAR(rig.ctl->status().y_m, 0.3, 1e-4);
}

// During a RESET (soft reset, banner, $I, $$, $H) the pose stays the last known one: no (0, 0)
// that would add a phantom 2 x 0.6 m to the mission's path.
TEST(GrblDriver, NoZeroPoseDuringAReset) {
  Rig rig({});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const auto move = rig.command(CommandKind::kMoveTo, 0.5, 0.4);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == move && s.phase == Phase::kSettled; }, 10.0))
      << rig.describe();
  const auto reset = rig.command(CommandKind::kReset);
  double min_dist = 1e9;
  ASSERT_TRUE(rig.run_until(
      [&](const GantryStatus& s) {
        min_dist = std::min(min_dist, std::hypot(s.x_m, s.y_m));
        return s.command_id == reset && s.phase == Phase::kSettled;
      },
      5.0))
      << rig.describe();
  EXPECT_GT(min_dist, 0.6) << "a pose near (0, 0) was reported during the reset";
  EXPECT_NEAR(rig.ctl->status().x_m, 0.798, 1e-6) << "homed again";
}

// main.c + an Arduino's DTR line: opening the port reboots the board (1 s bootloader here). The
// driver waits for that banner instead of sending 0x18 into the reboot; the fake logs each reset.
TEST(GrblDriver, WaitsForTheDtrResetBannerOnOpen) {
  GrblParams gp;
  gp.boot_wait_s = 2.0;
  const double t0 = ipt::time::monotonic_s();
  Rig rig({"boot_delay_s=1.0"}, gp);
  ASSERT_TRUE(rig.run_until(settled, 6.0)) << rig.describe();
  EXPECT_GT(ipt::time::monotonic_s() - t0, 1.0);
  const std::string log = rig.fake->log();
  EXPECT_NE(log.find("port opened: DTR reset"), std::string::npos) << log;
  // After our open: the DTR boot, one Alarm (boot lock), then homing. A 0x18 arriving after the
  // boot would show as a second Boot before the homing.
  const std::string after_open = log.substr(log.find("port opened: DTR reset"));
  auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = after_open.find(what); at != std::string::npos; at = after_open.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_LE(count("state Boot"), 1u) << log;
  EXPECT_EQ(count("state Alarm"), 1u) << log;
}

TEST(GrblDriver, SoftResetsForABannerWhenTheBoardDoesNotReboot) {
  GrblParams gp;
  gp.boot_wait_s = 0.3;
  Rig rig({"dtr_reset_on_open=false"}, gp);
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_EQ(rig.fake->log().find("DTR reset"), std::string::npos);
}

// A bent MOVE_TO over the real protocol: one $J= jog per leg, the second sent once GRBL reports
// Idle at the via point, SETTLED only at the target.
TEST(GrblDriver, BentMoveIsOneJogPerLeg) {
  Rig rig({"start_x_mm=400", "start_y_mm=400"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const Command c = rig.bent_move_to(0.5, 0.4, {0.45, 0.48});
  EXPECT_EQ(rig.ctl->status().result, Result::kAccepted) << rig.describe();
  double min_x = 1;
  ASSERT_TRUE(rig.run_until(
      [&](const GantryStatus& s) {
        min_x = std::min(min_x, s.x_m);
        return s.phase == Phase::kSettled && s.command_id == c.id;
      },
      15.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NEAR(min_x, 0.45, 1e-3) << rig.describe();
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
  Rig rig({"homing_dir_mask=3"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const auto move = rig.command(CommandKind::kMoveTo, 0.1, 0.1);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == move && s.result == Result::kCompleted; }, 10.0))
      << rig.describe();
  const auto home = rig.command(CommandKind::kHome);
  EXPECT_EQ(rig.ctl->status().phase, Phase::kHoming) << rig.describe();
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == home && s.phase == Phase::kSettled; }, 10.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted);
  EXPECT_NEAR(rig.ctl->status().x_m, 0.002, 1e-6);
}

TEST(GrblDriver, NoBannerIsAFault) {
  GrblParams gp;
  gp.banner_timeout_s = 0.5;
  gp.boot_wait_s = 0.5;
  Rig rig({"boot_delay_s=5"}, gp);
  const double t0 = ipt::time::monotonic_s();
  ASSERT_TRUE(rig.run_until(faulted, 3.0)) << rig.describe();
  EXPECT_LT(ipt::time::monotonic_s() - t0, 2.5);
  EXPECT_NE(rig.ctl->status().fault_text.find("no GRBL banner"), std::string::npos) << rig.describe();
  EXPECT_FALSE(rig.ctl->status().ready) << "a faulted controller is not ready";
}

TEST(GrblDriver, NotReadyUntilTheBringUpIsOver) {
  // The banner comes 1 s late: until it and the unlock are through, the controller says "not
  // ready" (the estimator and mission wait for it), and a move is refused as bring-up in progress.
  GrblParams gp;
  gp.boot_wait_s = 2.0;  // longer than the boot: no 0x18 races the DTR banner (the next test has that race)
  Rig rig({"boot_delay_s=1", "start_x_mm=400", "start_y_mm=400"}, gp);
  rig.ctl->update(ipt::time::monotonic_s());
  EXPECT_FALSE(rig.ctl->status().ready) << rig.describe();
  rig.command(CommandKind::kMoveTo, 0.5, 0.3);
  EXPECT_EQ(rig.ctl->status().result, Result::kRefused) << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("bring-up"), std::string::npos) << rig.describe();
  ASSERT_TRUE(rig.run_until([](const GantryStatus& s) { return s.ready; }, 5.0)) << rig.describe();
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  EXPECT_TRUE(rig.ctl->status().ready);
}

// The board reboots just after its first banner (a brown-out, or our 0x18 racing the DTR boot):
// the $I and the `?` the driver sent after that banner die in the reboot (serial.c flushes its
// buffers on reset) and a second banner follows. The bring-up starts over and waits for no
// answer to the lost `?`: the controller settles and stays settled past the status timeout.
TEST(GrblDriver, RebootRightAfterTheBannerStartsTheBringUpOver) {
  Rig rig({"faults.brownout_on_first_byte=true", "boot_delay_s=0.3"});
  ASSERT_TRUE(rig.run_until(settled, 6.0)) << rig.describe();
  const std::string log = rig.fake->log();
  const std::size_t first = log.find("state Boot");
  ASSERT_NE(first, std::string::npos) << log;
  EXPECT_NE(log.find("state Boot", first + 1), std::string::npos) << "no second boot: the knob did not fire\n" << log;
  const double status_timeout_s = GrblParams{}.status_timeout_s;
  EXPECT_FALSE(rig.run_until(faulted, status_timeout_s + 0.5)) << rig.describe();
  EXPECT_TRUE(rig.ctl->status().ready) << rig.describe();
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
  Rig rig({"faults.silent_after_s=1.5"}, gp);
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  ASSERT_TRUE(rig.run_until(faulted, 4.0)) << rig.describe();
  EXPECT_NE(rig.ctl->status().fault_text.find("no status report"), std::string::npos) << rig.describe();
}

TEST(GrblDriver, StopCancelsTheJog) {
  Rig rig({"time_scale=1", "homing_dir_mask=3"});
  ASSERT_TRUE(rig.run_until(settled, 8.0)) << rig.describe();
  const auto move = rig.command(CommandKind::kMoveTo, 0.002, 0.2, 0.03);  // 198 mm at 30 mm/s: ~7 s
  ASSERT_TRUE(rig.run_until([](const GantryStatus& s) { return s.y_m > 0.012; }, 3.0)) << rig.describe();
  const auto stop = rig.command(CommandKind::kStop);
  ASSERT_TRUE(rig.run_until(settled, 3.0)) << rig.describe();
  EXPECT_EQ(rig.ctl->status().command_id, stop);
  EXPECT_EQ(rig.ctl->status().result, Result::kCancelled) << rig.describe();
  EXPECT_LT(rig.ctl->status().y_m, 0.15) << "stopped at the target: the stop did nothing";
  (void)move;
}

TEST(GrblDriver, SoftResetInMotionRecovers) {
  Rig rig({"time_scale=1", "homing_dir_mask=3"});
  ASSERT_TRUE(rig.run_until(settled, 8.0)) << rig.describe();
  rig.command(CommandKind::kMoveTo, 0.002, 0.2, 0.03);
  ASSERT_TRUE(rig.run_until([](const GantryStatus& s) { return s.y_m > 0.007; }, 3.0)) << rig.describe();
  const auto reset = rig.command(CommandKind::kReset);  // 0x18: GRBL answers ALARM:3 + banner, then $H
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == reset && s.phase == Phase::kSettled; }, 8.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NE(rig.fake->log().find("state Alarm"), std::string::npos);
  EXPECT_NEAR(rig.ctl->status().y_m, 0.002, 1e-6) << "homed again after the reset";
}

// gcode.c: a G54 work offset (here stored in EEPROM, G10 L2) would move a G90 jog; the driver's
// G53 jogs land on the target, and WPos + WCO reports give the machine position back.
TEST(GrblDriver, WposWithWcoAndShuffledFields) {
  Rig rig({"report_wpos=true", "wco_x_mm=-310", "wco_y_mm=-420", "fs_first=true", "homing_dir_mask=3"});
  ASSERT_TRUE(rig.run_until(settled, 5.0)) << rig.describe();
  const auto id = rig.command(CommandKind::kMoveTo, 0.2, 0.7);
  ASSERT_TRUE(rig.run_until([&](const GantryStatus& s) { return s.command_id == id && s.phase == Phase::kSettled; }, 10.0))
      << rig.describe();
  EXPECT_EQ(rig.ctl->status().result, Result::kCompleted) << rig.describe();
  EXPECT_NEAR(rig.ctl->status().x_m, 0.2, 1e-3);
  EXPECT_NEAR(rig.ctl->status().y_m, 0.7, 1e-3);
  EXPECT_NEAR(rig.physical_mm().first, 200.0, 1e-3) << rig.fake->log();
  EXPECT_NEAR(rig.physical_mm().second, 700.0, 1e-3) << rig.fake->log();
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
  gp.boot_wait_s = 1.0;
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
  const std::vector<std::string> argv = {IPT_BIN_DIR "/ipt-fake-grbl", "--link", dir / "grbl", "--set", "time_scale=20",
                                         "--set", "boot_delay_s=0.2", "--set", "homing_seek_mm_min=20000"};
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
  Child fake({IPT_BIN_DIR "/ipt-fake-grbl", "--path-file", dir / "port", "--set", "boot_delay_s=0.2", "--set",
              "time_scale=20", "--set", "homing_seek_mm_min=20000"},
             dir / "fake.log");
  ASSERT_TRUE(ipt::test::wait_until([&] { return std::filesystem::exists(dir / "port"); }, 5.0)) << fake.log();
  std::string path = ipt::test::read_file(dir / "port");
  while (!path.empty() && (path.back() == '\n' || path.back() == '\r')) path.pop_back();
  EXPECT_EQ(path.rfind("/dev/pts/", 0), 0u) << path;
  GrblParams gp;
  gp.port = path;
  gp.boot_wait_s = 1.0;
  GrblGantry driver(gp);
  driver.start(ipt::time::monotonic_s());
  ASSERT_TRUE(ipt::test::wait_until([&] { return driver.update(ipt::time::monotonic_s()).phase == DriverPhase::kIdle; }, 5.0))
      << driver.update(ipt::time::monotonic_s()).fault_text << "\n" << fake.log();
}
