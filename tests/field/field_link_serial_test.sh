#!/usr/bin/env bash
# Tier 4, no root: ipt-node-sim (serial LoRa modem on a pty) -> ipt-bridge -> DDS -> ipt-node-archive,
# with bursty Gilbert-Elliott loss both ways, 10 % duplicated and 15 % corrupted frames, and the bridge
# killed (SIGKILL) and restarted mid-upload, then the archive restarted. Every reading the node
# ever stored must end in the archive exactly once and be deleted on the node.
#   field_link_serial_test.sh BIN_DIR PROFILES DOMAIN
set -u
bin=${1:?}; profiles=${2:?}; domain=${3:?}
here=$(cd "$(dirname "$0")" && pwd)
FIELD_WORK=$(mktemp -d /tmp/ipt-field-serial-XXXXXX)
source "$here/lib.sh"
trap 'field_cleanup; rm -rf "$FIELD_WORK"' EXIT
trap 'exit 1' INT TERM
common=(--profiles "$profiles" --domain "$domain" --log-level info)

cat > "$FIELD_WORK/node.yaml" <<YAML
node: {radio_id: 1}
store: {path: $FIELD_WORK/node.store, history_days: 15, interval_s: 21600}
radio:
  duty_cycle: 0.1
  duplicate_probability: 0.1
  corrupt_probability: 0.15
  uplink: {p_good_to_bad: 0.1, p_bad_to_good: 0.3, loss_good: 0.1, loss_bad: 0.7}
  downlink: {p_good_to_bad: 0.1, p_bad_to_good: 0.3, loss_good: 0.1, loss_bad: 0.7}
upload: {report_period_s: 3, ack_timeout_s: 4, window_chunks: 3}
transport: {backend: serial, serial_link: $FIELD_WORK/modem}
plant: {model: fixed, fixed_v: 0}
sim: {seed: 11}
YAML
cat > "$FIELD_WORK/bridge.yaml" <<YAML
store: {path: $FIELD_WORK/bridge.sqlite}
transport: {backend: serial, serial_port: $FIELD_WORK/modem}
dds: {republish_s: 2, required_acker: fleet-archive}
YAML
cat > "$FIELD_WORK/archive.yaml" <<YAML
archive: {path: $FIELD_WORK/archive.sqlite, acker_id: fleet-archive}
YAML

start=$(date +%s)
field_start node timeout 170 "$bin/ipt-node-sim" "${common[@]}" --config "$FIELD_WORK/node.yaml"
field_wait 10 test -e "$FIELD_WORK/modem" || { field_log "node sim did not create its modem pty"; cat "$FIELD_WORK/node.log"; exit 1; }
field_start bridge timeout 170 "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge.yaml"
field_start archive timeout 170 "$bin/ipt-node-archive" "${common[@]}" --config "$FIELD_WORK/archive.yaml"

# Kill the bridge hard once some data is in the archive but not all.
field_wait 60 bash -c "[ \$(sqlite3 $FIELD_WORK/archive.sqlite 'SELECT COUNT(*) FROM readings' 2>/dev/null || echo 0) -ge 10 ]" ||
  { field_log "no data reached the archive in 60 s"; tail -n 20 "$FIELD_WORK"/*.log; exit 1; }
field_log "archive has $(archive_count "$FIELD_WORK/archive.sqlite") readings: killing the bridge (SIGKILL)"
field_stop bridge KILL
sleep 4
field_start bridge timeout 170 "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge.yaml"
sleep 5
field_log "restarting the archive (SIGTERM)"
field_stop archive TERM
field_start archive timeout 170 "$bin/ipt-node-archive" "${common[@]}" --config "$FIELD_WORK/archive.yaml"

if ! field_wait 120 all_delivered "$FIELD_WORK/node.store" "$FIELD_WORK/archive.sqlite"; then
  field_log "not everything delivered within the time limit"
fi
field_stop node TERM
sleep 1
rc=0
check_exactly_once "$FIELD_WORK/node.store" "$FIELD_WORK/archive.sqlite" || rc=1
bad=$(grep -o 'rejected input ([^)]*)' "$FIELD_WORK/bridge.log" | sort | uniq -c | tr '\n' ';')
field_log "bridge rejected (first of each kind per second logged): ${bad:-none}"
grep -q 'rejected input (bad CRC' "$FIELD_WORK/bridge.log" || { field_log "expected corrupted frames to be rejected by CRC"; rc=1; }
field_log "elapsed $(( $(date +%s) - start )) s"
grep -h 'node-sim: stored\|bridge: frames\|archive: readings' "$FIELD_WORK"/*.log | tail -n 3 >&2
[ $rc -eq 0 ] && echo "field link serial: PASS" || { echo "field link serial: FAIL"; tail -n 30 "$FIELD_WORK"/*.log; }
exit $rc
