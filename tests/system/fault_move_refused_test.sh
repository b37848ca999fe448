#!/usr/bin/env bash
# The actuator refuses every move (sim failure knob): the mission ends FAILED naming the refusal.
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init fault_move_refused "$3"
sys_launch "$SYS_ROOT/deploy/sim-local.yaml" --arg actuator=--set --arg actuator=sim.failure.refuse_moves=true
sys_mission recharge --timeout 60
sys_check "mission FAILED (phase $(json_str phase))" [ "$(json_str phase)" = FAILED ]
sys_check "error names the refusal: '$(json_str error_text)'" contains "$(json_str error_text)" "refused"
sys_check "missionctl exit 1 ($SYS_RC)" [ "$SYS_RC" = 1 ]
sys_finish
