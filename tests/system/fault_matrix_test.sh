#!/usr/bin/env bash
# The fault matrix of issue 12, one component per run: on the main job (deploy/sim-local.yaml
# under ipt-launch), COMPONENT is killed (SIGKILL) in ALIGNING, in CHARGING and in COLLECTING, and
# frozen (SIGSTOP) for 20 s once, one recharge mission per fault. ipt-launch restarts what dies
# (and its watchdog kills what stays frozen for 10 s). Every mission must end within 60 s of its
# fault: DONE, or FAILED/PARTIAL with a reason; a DONE with readings still on the node is a false
# success. A last mission without a fault collects what a failed one left behind, and then every
# reading the node ever created (its ledger, store.ledger_path) is in the archive exactly once with
# the values the node stored, and the node holds none.
#   fault_matrix_test.sh BIN ROOT DOMAIN COMPONENT [FREEZE_PHASE]
SYS_BIN=$1 SYS_ROOT=$2; source "$(dirname "$0")/lib.sh"
who=${4:?component: actuator sensor estimator mission node-archive node bridge}
freeze_phase=${5:-CHARGING}
sys_init "fault_matrix_$who" "$3"
command -v sqlite3 >/dev/null || { sys_log "SKIP: sqlite3 not installed"; exit 77; }
store="$SYS_TMP/node-1.store"
ledger="$SYS_TMP/node-1.ledger"
archive="$SYS_TMP/node-archive.sqlite"
# 90 days of readings (360) so that a collect is still under way when the mission reaches
# COLLECTING; 40 J so that CHARGING lasts a few seconds.
sys_launch "$SYS_ROOT/deploy/sim-local.yaml" --arg mission=--set=target_energy_j=40 \
  --arg node=--set=store.history_days=90 --arg node=--set=store.ledger_path="$ledger"
pid_of() { sed -n "s/.*started $1 (pid \([0-9]*\)).*/\1/p" "$SYS_TMP/launch.log" | tail -n 1; }
stored() { grep -c '^R ' "$store" || true; }
outcomes=()

# One mission with one fault: kill|freeze in PHASE.
run_case() {
  local how=$1 phase=$2 pid="" fault_s end_s
  sys_mission_bg recharge --timeout 150
  if sys_wait_output 90 "\] $phase "; then
    pid=$(pid_of "$who")
    fault_s=$(date +%s)
    if [ "$how" = kill ]; then
      kill -KILL "$pid"
      sys_log "killed ipt-$who (pid $pid) in $phase"
    else
      kill -STOP "$pid"
      sys_log "froze ipt-$who (pid $pid) in $phase for 20 s"
      ( sleep 20; kill -CONT "$pid" 2>/dev/null ) &
    fi
  else
    sys_log "the mission never reached $phase: $(tail -n 3 "$SYS_TMP/missionctl.out" | tr '\n' ' ')"
  fi
  sys_mission_wait
  end_s=$(date +%s)
  local phase_out error left
  phase_out=$(json_str phase) error=$(json_str error_text) left=$(stored)
  outcomes+=("$how/$phase: $phase_out${error:+ ($error)}, node holds $left")
  sys_check "$how/$phase: the fault happened in $phase" [ -n "$pid" ]
  [ -n "$pid" ] || return
  sys_check "$how/$phase: ended within 60 s of the fault ($((end_s - fault_s)) s)" [ $((end_s - fault_s)) -le 60 ]
  case "$phase_out" in
    DONE) sys_check "$how/$phase: DONE with no reading left on the node ($left)" [ "$left" -eq 0 ] ;;
    FAILED | PARTIAL) sys_check "$how/$phase: $phase_out says why ('$error')" [ -n "$error" ] ;;
    *) sys_check "$how/$phase: ended DONE, FAILED or PARTIAL (got '$phase_out')" false ;;
  esac
  # The next mission starts with every component up again (a frozen one is thawed or restarted).
  local i left_s=$((fault_s + 20 - $(date +%s)))
  [ "$how" = freeze ] && [ "$left_s" -gt 0 ] && sleep "$left_s"
  for i in $(seq 1 100); do
    p=$(pid_of "$who")
    [ -n "$p" ] && kill -0 "$p" 2>/dev/null && [ "$(ps -o stat= -p "$p" | cut -c1)" != T ] && break
    sleep 0.2
  done
}

# COLLECTING first, while the seeded backlog still has readings to send.
run_case kill COLLECTING
run_case kill ALIGNING
run_case kill CHARGING
run_case freeze "$freeze_phase"

# No later mission is poisoned by an earlier fault, and it takes what was left.
sys_mission recharge --timeout 150
error=$(json_str error_text)
outcomes+=("clean: $(json_str phase)${error:+ ($error)}, node holds $(stored)")
sys_check "a clean mission after the faults ends DONE ($(json_str phase): $(json_str error_text))" [ "$(json_str phase)" = DONE ]
for line in "${outcomes[@]}"; do sys_log "outcome $who $line"; done

# Every reading the node created, once, unaltered (the codes' steps: 0.6/4095, 0.02 K from
# 243.15 K, 0.001 S/m), and nothing else.
created=$(grep -c '^R ' "$ledger" || true)
{
  echo "CREATE TEMP TABLE node(record_id INTEGER PRIMARY KEY, taken_s INTEGER, vwc INTEGER, temperature INTEGER, conductivity INTEGER);"
  awk '$1=="R"{printf "INSERT INTO node VALUES(%d,%d,%d,%d,%d);\n", $2, $3, $4, $5, $6}' "$ledger"
  cat <<'SQL'
SELECT 'missing ' || n.record_id FROM node n LEFT JOIN readings r ON r.node='node-1' AND r.record_id=n.record_id
WHERE r.record_id IS NULL;
SELECT 'altered ' || n.record_id FROM node n JOIN readings r ON r.node='node-1' AND r.record_id=n.record_id
WHERE r.taken_ns != n.taken_s * 1000000000 OR abs(r.vwc - n.vwc * 0.6 / 4095.0) > 1e-9
   OR abs(r.temperature_k - (243.15 + n.temperature * 0.02)) > 1e-9 OR abs(r.conductivity_s_m - n.conductivity * 0.001) > 1e-9;
SELECT 'doubled ' || record_id FROM readings GROUP BY node, record_id HAVING COUNT(*) > 1;
SELECT 'unknown ' || r.record_id FROM readings r LEFT JOIN node n USING(record_id) WHERE n.record_id IS NULL;
SQL
} > "$SYS_TMP/check.sql"
bad=$(sqlite3 "$archive" < "$SYS_TMP/check.sql" 2>&1)
got=$(sqlite3 "$archive" "SELECT COUNT(*) FROM readings" 2>&1)
sys_check "the node created $created readings and holds $(stored)" [ "$(stored)" -eq 0 ]
sys_check "archive holds $got: each created reading once, unaltered, nothing else${bad:+: $(echo "$bad" | head -n 5 | tr '\n' ' ')}" \
  bash -c "[ -z '$bad' ] && [ '$got' = '$created' ] && [ '$created' -gt 0 ]"
sys_finish
