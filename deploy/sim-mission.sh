#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs one full simulated recharge mission with
# every component a separate process talking over DDS.
#   deploy/sim-mission.sh [--seed N] [--missions N] [--receiver X,Y] [--domain N]
set -euo pipefail
source "$(dirname "$0")/lib/common.sh"
ipt_ensure_packages "$IPT_ROOT/deploy/packages.txt"
ipt_build -DIPT_BUILD_TESTS=OFF
BIN="$IPT_BUILD_DIR/bin"
if [ -x "$BIN/ipt-launch" ] && [ -x "$IPT_ROOT/deploy/run-sim-mission.sh" ]; then
  exec "$IPT_ROOT/deploy/run-sim-mission.sh" "$@"
fi
# Until the mission components exist this runs the DDS smoke exchange of every QoS role, and says so.
ipt_log "mission components not built yet: running the DDS smoke exchange instead"
for role in stream command state; do
  "$IPT_ROOT/tests/dds/smoke_test.sh" "$BIN" "$IPT_ROOT/deploy/qos/profiles.xml" "$role" 21
done
"$IPT_ROOT/tests/dds/smoke_test.sh" "$BIN" "$IPT_ROOT/deploy/qos/profiles.xml" state 22 late
