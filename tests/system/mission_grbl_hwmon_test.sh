#!/usr/bin/env bash
# The full mission with ipt-actuator --driver grbl against ipt-fake-grbl on a pty and ipt-sensor
# --driver hwmon over a fake sysfs tree fed from the plant: swapping the drivers is config only.
# The fake behaves like GRBL 1.1h with soft limits on ($20=1, machine space [-800, 0] mm) and the
# actuator homes at startup (grbl.startup: home, no status reports during the cycle); SYS_FAKE_ARGS
# adds fake settings (e.g. the far-corner home of mission_grbl_far_home_test.sh).
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init "${SYS_TEST_NAME:-mission_grbl_hwmon}" "$3"
rx=0.30; ry=0.58
# The feeder plays the device: its root and hidden receiver for this run.
sed -e "s|^root:.*|root: \"$SYS_TMP/hwmon\"|" -e "s|^\(  receiver_x_m:\).*|\1 $rx|" -e "s|^\(  receiver_y_m:\).*|\1 $ry|" \
  "$SYS_ROOT/deploy/configs/sensor-sysfs-feeder.yaml" > "$SYS_TMP/feeder.yaml"
fake_args=""
for kv in soft_limits=true homing_enabled=true ${SYS_FAKE_ARGS:-}; do fake_args="$fake_args --arg fake-grbl=--set --arg fake-grbl=$kv"; done
sys_launch "$(dirname "$0")/sim-grbl-hwmon.yaml" --config-for feeder="$SYS_TMP/feeder.yaml" $fake_args \
  --arg actuator=--set --arg actuator=grbl.startup=home ${SYS_EXTRA_LAUNCH_ARGS:-}
sys_mission recharge --truth $rx,$ry --energy 20 --timeout 150
if [ "${SYS_EXPECT:-done}" = done ]; then
  sys_check "mission DONE (phase $(json_str phase): $(json_str error_text))" [ "$(json_str phase)" = DONE ]
  sys_check "gantry within 1 cm of the hidden receiver ($(json_num gantry_error_m) m)" num_lt "$(json_num gantry_error_m)" 0.01
  sys_check "charged to the target ($(json_num energy_delivered_j) J >= 20 J)" num_ge "$(json_num energy_delivered_j)" 20
  sys_check "the actuator ran the grbl driver" grep -q "driver grbl" "$SYS_TMP/launch.log"
  sys_check "the sensor ran the hwmon driver" grep -q "driver hwmon" "$SYS_TMP/launch.log"
  sys_check "the fake GRBL ran with soft limits on" grep -q 'settings: .*\$20=1' "$SYS_TMP/launch.log"
  sys_check "the actuator homed at startup" grep -q "gantry HOMING" "$SYS_TMP/launch.log"
  sys_check "no jog was refused (error:15)" bash -c "! grep -q 'error:15' '$SYS_TMP/launch.log'"
  [ -z "${SYS_FAKE_ARGS:-}" ] && SYS_EXPECT_HOME="0.0020, 0.0020"  # the shipped $23=3: min-end corner
  if [ -n "${SYS_EXPECT_HOME:-}" ]; then
    sys_check "homed to $SYS_EXPECT_HOME" grep -q "gantry SETTLED at ($SYS_EXPECT_HOME)" "$SYS_TMP/launch.log"
  fi
else
  sys_check "mission FAILED (phase $(json_str phase))" [ "$(json_str phase)" = FAILED ]
  sys_check "error names the gantry fault: '$(json_str error_text)'" contains "$(json_str error_text)" "$SYS_EXPECT"
fi
sys_finish
