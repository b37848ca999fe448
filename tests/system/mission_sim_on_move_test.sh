#!/usr/bin/env bash
# The simulated mission with sensing on the move: TransmitterSamples taken while the gantry travels
# are fused, each stamped with the pose interpolated from GantryState.
SYS_TEST_NAME=mission_sim_on_move SYS_EXPECT_ON_MOVE=1 \
  SYS_EXTRA_LAUNCH_ARGS="--arg estimator=--set --arg estimator=on_move.enabled=true" \
  exec "$(dirname "$0")/mission_sim_test.sh" "$@"
