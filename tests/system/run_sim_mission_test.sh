#!/usr/bin/env bash
# The main job's script (deploy/run-sim-mission.sh, what deploy/sim-mission.sh runs after the build):
# two missions in a row at another placement and seed, both DONE, summary printed, processes gone;
# the summary reports the records collected (MissionStatus.records_collected) and every reading
# the node created is in the archive exactly once.
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init run_sim_mission "$3"
IPT_BUILD_DIR=$(dirname "$SYS_BIN") timeout 200 "$SYS_ROOT/deploy/run-sim-mission.sh" --domain "$SYS_DOMAIN" \
  --seed 5 --receiver 0.25,0.2 --missions 2 --energy 10 > "$SYS_TMP/run.log" 2>&1
rc=$?
sys_check "exit 0 ($rc)" [ $rc = 0 ]
sys_check "two missions DONE" [ "$(grep -c '"phase":"DONE"' "$SYS_TMP/run.log")" = 2 ]
sys_check "summary has the final error" grep -q "final error:" "$SYS_TMP/run.log"
sys_check "summary has the time at real speed" grep -q "at the real 3 cm/s" "$SYS_TMP/run.log"
collected=$(sed -n 's/^  records collected: *\([0-9]*\).*/\1/p' "$SYS_TMP/run.log")
created=$(sed -n 's/^  node-1 readings: *\([0-9]*\) created.*/\1/p' "$SYS_TMP/run.log")
sys_check "summary reports the records collected (${collected:-none})" [ -n "$collected" ]
# The missions collected node data. A powered node uploads whenever the transmitter reaches it, which
# can be before a mission starts, so the missions count at most what was created; the archive check
# below proves every reading arrived exactly once.
some_collected() { [ -n "$created" ] && [ "${collected:-0}" -gt 0 ] && [ "${collected:-0}" -le "$created" ]; }
sys_check "records collected ${collected:-none}, 0 < collected <= created ${created:-none}" some_collected
sys_check "archive holds every reading exactly once" grep -q "exactly once: *yes" "$SYS_TMP/run.log"
no_components() { ! pgrep -f "/ipt-[a-z-]+ .*--domain $SYS_DOMAIN( |\$)" > /dev/null; }
sys_check "no component left on domain $SYS_DOMAIN" no_components
sys_check "bad option rejected with 64" bash -c "IPT_BUILD_DIR=$(dirname "$SYS_BIN") '$SYS_ROOT/deploy/run-sim-mission.sh' --receiver 2,2 >/dev/null 2>&1; [ \$? = 64 ]"
sys_finish
