# Shared by the system tests: real processes over DDS, each test on its own domain, everything
# stopped on exit. Source it, then: sys_init NAME DOMAIN; sys_launch MANIFEST [ipt-launch args];
# sys_mission [missionctl args] (sets RESULT); sys_expect ...
set -u
SYS_BIN=${SYS_BIN:?set SYS_BIN to the build bin dir}
SYS_ROOT=${SYS_ROOT:?set SYS_ROOT to the source dir}
SYS_PIDS=()
SYS_FAIL=0
RESULT=""

sys_log() { printf '[%s %s] %s\n' "$(date +%H:%M:%S)" "${SYS_NAME:-system}" "$*"; }

sys_cleanup() {
  local rc=$?
  for p in "${SYS_PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for p in "${SYS_PIDS[@]}"; do
    for _ in $(seq 1 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null
  done
  wait 2>/dev/null
  if [ $rc -ne 0 ] || [ $SYS_FAIL -ne 0 ]; then
    sys_log "FAILED; last log lines:"
    for f in "$SYS_TMP"/*.log; do [ -f "$f" ] && { echo "== $f"; tail -n 40 "$f"; }; done
  fi
  if [ -n "${SYS_KEEP:-}" ]; then sys_log "kept $SYS_TMP (SYS_KEEP set)"; else rm -rf "$SYS_TMP"; fi
}

sys_init() {
  SYS_NAME=$1
  SYS_DOMAIN=$2
  SYS_TMP=$(mktemp -d "${TMPDIR:-/tmp}/ipt-$1.XXXXXX")
  export IPT_RUN_DIR=$SYS_TMP
  trap sys_cleanup EXIT
  trap 'exit 130' INT TERM
}

# Starts ipt-launch in the background (log: $SYS_TMP/launch.log); extra args go to ipt-launch.
sys_launch() {
  local manifest=$1; shift
  timeout 300 "$SYS_BIN/ipt-launch" "$manifest" --domain "$SYS_DOMAIN" "$@" >> "$SYS_TMP/launch.log" 2>&1 &
  SYS_PIDS+=($!)
  SYS_LAUNCHER=$!
}

# Starts one process in the background with a log file named after it; SYS_PID_<name> is its pid
# (the process itself, not a wrapper, so a test can kill it).
sys_start() {
  local name=$1; shift
  "$@" >> "$SYS_TMP/$name.log" 2>&1 &
  SYS_PIDS+=($!)
  eval "SYS_PID_$name=$!"
}

# Runs ipt-missionctl in the foreground; RESULT holds the last RESULT json, SYS_RC its exit code.
sys_mission() {
  sys_mission_bg "$@"
  sys_mission_wait
}
# The same in two halves, so a test can break something while the mission runs.
sys_mission_bg() {
  : > "$SYS_TMP/missionctl.out"
  timeout 200 "$SYS_BIN/ipt-missionctl" --domain "$SYS_DOMAIN" --log-level warn "$@" > "$SYS_TMP/missionctl.out" 2>&1 &
  SYS_MISSIONCTL=$!
}
# Waits (up to TIMEOUT_S) until the running missionctl printed a line matching the ERE.
sys_wait_output() {
  local end=$(( $(date +%s) + $1 ))
  while [ "$(date +%s)" -lt "$end" ]; do
    grep -Eq "$2" "$SYS_TMP/missionctl.out" && return 0
    kill -0 "$SYS_MISSIONCTL" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
sys_mission_wait() {
  wait "$SYS_MISSIONCTL"
  SYS_RC=$?
  cat "$SYS_TMP/missionctl.out" >> "$SYS_TMP/missionctl.log"
  RESULT=$(grep '^RESULT ' "$SYS_TMP/missionctl.out" | tail -n 1 | cut -c8-)
  sys_log "missionctl exit $SYS_RC: $(grep -E '^  (error|final error|energy|moves|duration)' "$SYS_TMP/missionctl.out" | tr -s ' ' | tr '\n' ';')"
}

json_str() { printf '%s' "$RESULT" | grep -o "\"$1\":\"[^\"]*\"" | head -n1 | sed 's/^[^:]*:"//; s/"$//'; }
json_num() { printf '%s' "$RESULT" | grep -o "\"$1\":[-0-9.eE+]*" | head -n1 | cut -d: -f2; }

sys_check() {  # sys_check DESCRIPTION COMMAND...
  local what=$1; shift
  if "$@"; then sys_log "ok   $what"; else sys_log "FAIL $what"; SYS_FAIL=1; fi
}
num_lt() { awk -v a="$1" -v b="$2" 'BEGIN{exit !(a != "" && a+0 < b+0)}'; }
num_ge() { awk -v a="$1" -v b="$2" 'BEGIN{exit !(a != "" && a+0 >= b+0)}'; }
contains() { case "$1" in *"$2"*) return 0 ;; *) return 1 ;; esac; }

sys_finish() {
  [ $SYS_FAIL -eq 0 ] && sys_log "PASSED" || sys_log "FAILED"
  exit $SYS_FAIL
}
