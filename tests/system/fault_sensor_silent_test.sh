#!/usr/bin/env bash
# The sensor stops publishing mid-alignment (sim failure knob): the mission ends FAILED, never hangs.
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init fault_sensor_silent "$3"
sys_launch "$SYS_ROOT/deploy/sim-local.yaml" --arg sensor=--set --arg sensor=sim.silent_after_s=4 \
  --arg sensor=--set --arg sensor=plant.receiver_x_m=0.1 --arg sensor=--set --arg sensor=plant.receiver_y_m=0.7
sys_mission recharge --timeout 60
sys_check "mission FAILED (phase $(json_str phase))" [ "$(json_str phase)" = FAILED ]
sys_check "error names the silent sensor: '$(json_str error_text)'" contains "$(json_str error_text)" "sensor"
sys_finish
