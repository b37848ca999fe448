#!/usr/bin/env bash
# The full mission with ipt-actuator --driver grbl against ipt-fake-grbl on a pty and ipt-sensor
# --driver hwmon over a fake sysfs tree fed from the plant: swapping the drivers is config only.
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init "${SYS_TEST_NAME:-mission_grbl_hwmon}" "$3"
rx=0.30; ry=0.58
# The feeder plays the device: its root and hidden receiver for this run.
sed -e "s|^root:.*|root: \"$SYS_TMP/hwmon\"|" -e "s|^\(  receiver_x_m:\).*|\1 $rx|" -e "s|^\(  receiver_y_m:\).*|\1 $ry|" \
  "$SYS_ROOT/deploy/configs/sensor-sysfs-feeder.yaml" > "$SYS_TMP/feeder.yaml"
sys_launch "$(dirname "$0")/sim-grbl-hwmon.yaml" --config-for feeder="$SYS_TMP/feeder.yaml" ${SYS_EXTRA_LAUNCH_ARGS:-}
sys_mission recharge --truth $rx,$ry --energy 20 --timeout 150
if [ "${SYS_EXPECT:-done}" = done ]; then
  sys_check "mission DONE (phase $(json_str phase): $(json_str error_text))" [ "$(json_str phase)" = DONE ]
  sys_check "gantry within 1 cm of the hidden receiver ($(json_num gantry_error_m) m)" num_lt "$(json_num gantry_error_m)" 0.01
  sys_check "charged to the target ($(json_num energy_delivered_j) J >= 20 J)" num_ge "$(json_num energy_delivered_j)" 20
  sys_check "the actuator ran the grbl driver" grep -q "driver grbl" "$SYS_TMP/launch.log"
  sys_check "the sensor ran the hwmon driver" grep -q "driver hwmon" "$SYS_TMP/launch.log"
else
  sys_check "mission FAILED (phase $(json_str phase))" [ "$(json_str phase)" = FAILED ]
  sys_check "error names the gantry fault: '$(json_str error_text)'" contains "$(json_str error_text)" "$SYS_EXPECT"
fi
sys_finish
