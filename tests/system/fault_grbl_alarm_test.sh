#!/usr/bin/env bash
# The fake GRBL answers its banner 3 s late (a slow controller bring-up: the mission is commanded
# while the actuator still reports "not ready", and waits for it instead of having a move refused),
# then raises ALARM:1 (hard limit) half-way through the 2nd jog: the mission ends FAILED naming the
# gantry fault.
SYS_TEST_NAME=fault_grbl_alarm SYS_EXPECT="ALARM:1" \
  SYS_EXTRA_LAUNCH_ARGS="--arg fake-grbl=--set --arg fake-grbl=faults.alarm_on_jog=2 --arg fake-grbl=--set --arg fake-grbl=banner_delay_s=3" \
  exec "$(dirname "$0")/mission_grbl_hwmon_test.sh" "$@"
