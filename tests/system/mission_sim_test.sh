#!/usr/bin/env bash
# A full simulated recharge mission, every component a separate process over DDS (deploy/sim-local.yaml):
# aligned within 1 cm of the hidden receiver, charged to the target energy, status DONE.
#   mission_sim_test.sh BIN_DIR SOURCE_DIR DOMAIN
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init "${SYS_TEST_NAME:-mission_sim}" "$3"
rx=0.62; ry=0.27
sys_launch "$SYS_ROOT/deploy/sim-local.yaml" \
  --arg sensor=--set --arg sensor=plant.receiver_x_m=$rx --arg sensor=--set --arg sensor=plant.receiver_y_m=$ry \
  --arg node=--set --arg node=plant.receiver_x_m=$rx --arg node=--set --arg node=plant.receiver_y_m=$ry \
  ${SYS_EXTRA_LAUNCH_ARGS:-}
sys_mission recharge --truth $rx,$ry --energy 20 --timeout 120
sys_check "mission DONE (exit $SYS_RC, phase $(json_str phase): $(json_str error_text))" [ "$(json_str phase)" = DONE ]
sys_check "gantry within 1 cm of the hidden receiver ($(json_num gantry_error_m) m)" num_lt "$(json_num gantry_error_m)" 0.01
sys_check "estimate within 1 cm ($(json_num estimate_error_m) m)" num_lt "$(json_num estimate_error_m)" 0.01
sys_check "charged to the target ($(json_num energy_delivered_j) J >= 20 J)" num_ge "$(json_num energy_delivered_j)" 20
sys_check "efficiency reported ($(json_num efficiency))" num_ge "$(json_num efficiency)" 0.2
sys_check "progress was shown" grep -q "ALIGNING .*spread" "$SYS_TMP/missionctl.out"
if [ -n "${SYS_EXPECT_ON_MOVE:-}" ]; then
  n=$(grep -o 'readings (+[0-9]* on the move)' "$SYS_TMP/launch.log" | tail -n1 | grep -o '+[0-9]*' | tr -d +)
  sys_check "transmitter samples were fused on the move (${n:-none})" num_ge "${n:-0}" 1
  # The node's planner bends (ipt-bench: every one of 2000 nominal runs has a bent move, 98.5 %
  # of them the first); the mission is DONE only if the actuator drove the legs.
  sys_check "a bent move went through the actuator ($(grep -c 'through (' "$SYS_TMP/launch.log") of the moves)" \
    grep -q "move [0-9]*: to .* through (" "$SYS_TMP/launch.log"
fi
sys_finish
