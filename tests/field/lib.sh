# Shared by the field-link process tests. Source it; set FIELD_WORK first.
# Every process started with field_start is killed by field_cleanup (trap it on EXIT).
FIELD_PIDS=()
field_log() { printf '[%s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }

# field_start NAME CMD...: runs CMD in the background with output in $FIELD_WORK/NAME.log;
# the pid is in FIELD_PID_<NAME>. CMD must be an executable (timeout ..., ip netns exec ...), not a
# shell function: a function would run in a subshell whose children a kill would not reach.
field_start() {
  local name=$1; shift
  "$@" >>"$FIELD_WORK/$name.log" 2>&1 &
  local pid=$!
  FIELD_PIDS+=("$pid")
  printf -v "FIELD_PID_${name//-/_}" '%s' "$pid"
}

field_pid() { local v="FIELD_PID_${1//-/_}"; echo "${!v}"; }

# field_stop NAME [SIGNAL]: stops one started process and waits for it (bounded).
field_stop() {
  local pid; pid=$(field_pid "$1")
  [ -n "$pid" ] || return 0
  # Processes run under timeout(1): TERM is forwarded to the child, KILL is not, so a hard kill
  # goes to the child (by parent pid) first.
  [ "${2:-TERM}" = KILL ] && pkill -KILL -P "$pid" 2>/dev/null
  kill -"${2:-TERM}" "$pid" 2>/dev/null
  for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -KILL "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  return 0
}

field_cleanup() {
  local p
  for p in "${FIELD_PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
  sleep 0.5
  for p in "${FIELD_PIDS[@]}"; do pkill -KILL -P "$p" 2>/dev/null; kill -KILL "$p" 2>/dev/null; done
  wait 2>/dev/null
}

# field_small_disk DIR: a 4 MB tmpfs on DIR/disk (root) for the full-disk tests; the EXIT trap
# stops the test's processes, unmounts it and removes DIR. Exits 77 (skip) where it cannot mount.
field_small_disk() {
  local w=$1
  mkdir "$w/disk"
  mount -t tmpfs -o size=4m tmpfs "$w/disk" || { echo "SKIP: cannot mount a tmpfs here"; rm -rf "$w"; exit 77; }
  trap "field_cleanup; umount '$w/disk' 2>/dev/null; rm -rf '$w'" EXIT
  trap 'exit 1' INT TERM
}

# field_wait TIMEOUT_S CMD...: polls CMD every 0.5 s until it succeeds; 1 on timeout.
field_wait() {
  local timeout=$1; shift
  local end=$(( $(date +%s) + timeout ))
  while [ "$(date +%s)" -lt "$end" ]; do
    "$@" && return 0
    sleep 0.5
  done
  return 1
}

# Readings ever created by the node (next_record_id - 1) and still stored on it.
node_created() { awk '$1=="next_record_id"{print $2-1}' "$1"; }
node_stored() { grep -c '^R ' "$1" || true; }
archive_count() { sqlite3 "$1" "SELECT COUNT(*) FROM readings" 2>/dev/null || echo 0; }

# all_delivered NODE_STORE ARCHIVE: the node holds nothing and the archive holds every reading.
all_delivered() {
  local created stored got
  created=$(node_created "$1"); stored=$(node_stored "$1"); got=$(archive_count "$2")
  [ -n "$created" ] && [ "$stored" -eq 0 ] && [ "$got" -eq "$created" ]
}

# check_exactly_once NODE_STORE ARCHIVE: prints the figures; 0 when every created reading is in
# the archive exactly once (ids 1..N, no gap, no extra) and the node deleted them all.
check_exactly_once() {
  local created stored got distinct lo hi
  created=$(node_created "$1"); stored=$(node_stored "$1")
  read -r got distinct lo hi < <(sqlite3 -separator ' ' "$2" \
      "SELECT COUNT(*), COUNT(DISTINCT record_id), MIN(record_id), MAX(record_id) FROM readings")
  field_log "node created $created readings, still stores $stored; archive holds $got ($distinct distinct, ids $lo..$hi)"
  [ "$stored" -eq 0 ] && [ "$got" -eq "$created" ] && [ "$distinct" -eq "$created" ] &&
    [ "$lo" -eq 1 ] && [ "$hi" -eq "$created" ]
}

# field_lossless_link_configs DIR SEED REPORT_S ACK_S ARCHIVE_DB: node.yaml (an unpowered node
# that uploads its 15 days = 61 readings over a loss-free radio behind a pty modem), bridge.yaml
# and archive.yaml in DIR, for the archive tests (power cut, disk full).
field_lossless_link_configs() {
  local w=$1 seed=$2 report=$3 ack=$4 db=$5
  cat > "$w/node.yaml" <<YAML
node: {radio_id: 1}
store: {path: $w/node.store, history_days: 15, interval_s: 21600}
radio:
  duty_cycle: 0.5
  uplink: {p_good_to_bad: 0.0, p_bad_to_good: 1.0, loss_good: 0.0, loss_bad: 0.0}
  downlink: {p_good_to_bad: 0.0, p_bad_to_good: 1.0, loss_good: 0.0, loss_bad: 0.0}
upload: {report_period_s: $report, ack_timeout_s: $ack, window_chunks: 2}
transport: {backend: serial, serial_link: $w/modem}
plant: {model: fixed, fixed_v: 0}
sim: {seed: $seed}
YAML
  cat > "$w/bridge.yaml" <<YAML
store: {path: $w/bridge.sqlite}
transport: {backend: serial, serial_port: $w/modem}
dds: {republish_s: 2, required_acker: fleet-archive}
YAML
  printf 'archive: {path: %s, acker_id: fleet-archive}\n' "$db" > "$w/archive.yaml"
}
