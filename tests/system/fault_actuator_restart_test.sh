#!/usr/bin/env bash
# The actuator process is killed mid-alignment: the mission ends FAILED ("actuator silent"), never
# hangs. The actuator is started again: a new mission picks it up and completes.
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init fault_actuator_restart "$3"
start_actuator() {
  sys_start actuator "$SYS_BIN/ipt-actuator" --config "$SYS_ROOT/deploy/configs/actuator-sim.yaml" \
    --domain "$SYS_DOMAIN" --set sim.speed_up=3
}
sys_launch "$SYS_ROOT/deploy/sim-local.yaml" --exclude actuator \
  --arg sensor=--set --arg sensor=plant.receiver_x_m=0.15 --arg sensor=--set --arg sensor=plant.receiver_y_m=0.7 \
  --arg node=--set --arg node=plant.receiver_x_m=0.15 --arg node=--set --arg node=plant.receiver_y_m=0.7
start_actuator
sys_mission_bg recharge --timeout 90
if sys_wait_output 60 'ALIGNING +moves +[1-9]'; then
  kill -KILL "$SYS_PID_actuator"
  killed=1
  sys_log "killed the actuator (pid $SYS_PID_actuator) mid-alignment"
fi
sys_mission_wait
sys_check "actuator was killed mid-alignment" [ "${killed:-0}" = 1 ]
sys_check "mission FAILED (phase $(json_str phase))" [ "$(json_str phase)" = FAILED ]
sys_check "error names the silent actuator: '$(json_str error_text)'" contains "$(json_str error_text)" "actuator silent"
start_actuator
sys_mission recharge --truth 0.15,0.7 --energy 10 --timeout 120
sys_check "a new mission after the restart is DONE ($(json_str phase): $(json_str error_text))" [ "$(json_str phase)" = DONE ]
sys_check "and aligned within 1 cm ($(json_num gantry_error_m) m)" num_lt "$(json_num gantry_error_m)" 0.01
sys_finish
