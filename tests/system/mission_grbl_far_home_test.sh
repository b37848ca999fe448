#!/usr/bin/env bash
# The grbl+hwmon mission with GRBL's stock homing direction ($23=0): x and y home towards their
# max-end switches, MPos -pulloff there (limits.c limits_go_home), machine space [-800, 0] mm under
# $20=1. The driver maps it so that home is gantry (0.798, 0.798) m, the far corner, and the whole
# mission runs from there with soft limits on.
SYS_TEST_NAME=mission_grbl_far_home SYS_FAKE_ARGS="homing_dir_mask=0" SYS_EXPECT_HOME="0.7980, 0.7980" \
  exec "$(dirname "$0")/mission_grbl_hwmon_test.sh" "$@"
