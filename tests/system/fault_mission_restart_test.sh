#!/usr/bin/env bash
# ipt-mission killed (SIGKILL) in each phase of a recharge mission under ipt-launch (sim-local.yaml,
# which journals the mission to $IPT_RUN_DIR/mission-state.json): the launcher restarts it, it
# resumes the same mission from its journal, and the mission ends DONE under its own id, with the
# node's store empty and every reading in the archive exactly once (issue 12: "the restarted
# process is idle and has forgotten the mission; the operator waits 120 s").
#   phases: ALIGNING, CHARGING, COLLECTING (one mission each, in a row)
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
sys_init fault_mission_restart "$3"
command -v sqlite3 >/dev/null || { sys_log "SKIP: sqlite3 not installed"; exit 77; }
# Slower charging and a 1 s report period, so each phase lasts long enough to be hit.
sys_launch "$SYS_ROOT/deploy/sim-local.yaml" --arg mission=--set=target_energy_j=60 \
  --arg node=--set=store.history_days=40
store="$SYS_TMP/node-1.store"
archive="$SYS_TMP/node-archive.sqlite"
mission_pid() { sed -n 's/.*started mission (pid \([0-9]*\)).*/\1/p' "$SYS_TMP/launch.log" | tail -n 1; }
for phase in ALIGNING CHARGING COLLECTING; do
  : > "$SYS_TMP/missionctl.out"
  sys_mission_bg recharge --timeout 150
  if sys_wait_output 90 "\] $phase "; then
    before=$(mission_pid)
    kill -KILL "$before"
    sys_log "killed ipt-mission (pid $before) in $phase"
  else
    sys_log "never saw $phase"
    before=""
  fi
  sys_mission_wait
  sys_check "$phase: the mission process was killed in $phase" [ -n "$before" ]
  sys_check "$phase: ipt-launch restarted it (pid $before -> $(mission_pid))" bash -c "[ '$(mission_pid)' != '$before' ]"
  sys_check "$phase: it resumed the journaled mission" grep -q "resumed in $phase after a restart of ipt-mission" "$SYS_TMP/launch.log"
  sys_check "$phase: the mission ends DONE ($(json_str phase): $(json_str error_text))" [ "$(json_str phase)" = DONE ]
  ids=$(grep -o '"mission_id":[0-9]*' "$SYS_TMP/missionctl.out" | sort -u | wc -l)
  sys_check "$phase: one mission id from start to end ($ids)" [ "$ids" -eq 1 ]
done
# Peers killed (SIGKILL) and restarted by ipt-launch: the estimator while aligning (the mission
# sees it come back idle and re-sends START), the sensor while charging (its restart fits in
# faults.sensor_silent_s). Then ipt-mission frozen (SIGSTOP) while charging: the launcher's
# watchdog kills it, the restarted one resumes.
for case in estimator:ALIGNING sensor:CHARGING; do
  who=${case%%:*}; phase=${case#*:}
  : > "$SYS_TMP/missionctl.out"
  sys_mission_bg recharge --timeout 150
  pid=""
  if sys_wait_output 90 "\] $phase "; then
    pid=$(sed -n "s/.*started $who (pid \([0-9]*\)).*/\1/p" "$SYS_TMP/launch.log" | tail -n 1)
    kill -KILL "$pid"
    sys_log "killed ipt-$who (pid $pid) in $phase"
  fi
  sys_mission_wait
  sys_check "$who/$phase: killed" [ -n "$pid" ]
  sys_check "$who/$phase: the mission ends DONE ($(json_str phase): $(json_str error_text))" [ "$(json_str phase)" = DONE ]
done
# ipt-mission frozen (SIGSTOP, never continued) while charging (its 4th death, within sim-local's
# budget of 5): ipt-launch's watchdog (watchdog_s 10 in sim-local.yaml) kills it once its
# WATCHDOG=1 pings stop, the restarted one resumes.
: > "$SYS_TMP/missionctl.out"
sys_mission_bg recharge --timeout 150
frozen=""
if sys_wait_output 90 "\] CHARGING "; then
  frozen=$(mission_pid)
  kill -STOP "$frozen"
  sys_log "froze ipt-mission (pid $frozen) in CHARGING"
fi
sys_mission_wait
sys_check "frozen/CHARGING: the watchdog killed the frozen process" grep -q "mission (pid $frozen): no WATCHDOG=1" "$SYS_TMP/launch.log"
sys_check "frozen/CHARGING: the mission ends DONE ($(json_str phase): $(json_str error_text))" [ "$(json_str phase)" = DONE ]
[ "$(grep -c 'estimator came back idle' "$SYS_TMP/launch.log")" -ge 1 ] && sys_log "ok   the mission re-sent START to the restarted estimator" ||
  sys_log "note: the estimator had converged before it was killed (no START needed)"
created=$(awk '$1=="next_record_id"{print $2-1}' "$store")
left=$(grep -c '^R ' "$store" || true)
read -r got distinct < <(sqlite3 -separator ' ' "$archive" "SELECT COUNT(*), COUNT(DISTINCT record_id) FROM readings")
sys_check "no reading lost or doubled: node created $created, holds $left; archive $got ($distinct distinct)" \
  bash -c "[ '$left' = 0 ] && [ '$got' = '$created' ] && [ '$distinct' = '$created' ]"
sys_finish
