#!/usr/bin/env bash
# Tier 4, root (a small tmpfs): the bridge's custody store on a full disk (issue 12). ipt-node-sim
# (serial modem pty) -> ipt-bridge, whose SQLite store is on a 4 MB tmpfs that a filler file then
# fills up -> DDS -> ipt-node-archive. Every insert fails ("database or disk is full") and rolls
# back: the bridge must say so, stay up (no exit 70), publish and acknowledge nothing it could not
# keep (so the node keeps every reading and sends it again), and once the filler is removed
# recover by itself: every reading in the archive exactly once, the node's store empty.
#   bridge_disk_full_test.sh BIN_DIR PROFILES DOMAIN
set -u
bin=${1:?}; profiles=${2:?}; domain=${3:?}
here=$(cd "$(dirname "$0")" && pwd)
[ "$(id -u)" = 0 ] || { echo "SKIP: needs root (mount -t tmpfs)"; exit 77; }
command -v sqlite3 >/dev/null || { echo "SKIP: sqlite3 not installed"; exit 77; }
FIELD_WORK=$(mktemp -d /tmp/ipt-field-bridge-disk-full-XXXXXX)
source "$here/lib.sh"
W=$FIELD_WORK
field_small_disk "$W"
common=(--profiles "$profiles" --domain "$domain")
fail() { field_log "FAIL: $*"; tail -n 15 "$W"/*.log >&2; echo "bridge disk full: FAIL"; exit 1; }

field_lossless_link_configs "$W" 14 2 3 "$W/archive.sqlite"
sed -i "s|^store: {path: .*}|store: {path: $W/disk/bridge.sqlite}|" "$W/bridge.yaml"
grep -q "$W/disk/bridge.sqlite" "$W/bridge.yaml" || fail "could not point the bridge store at the tmpfs"

field_start archive timeout 150 "$bin/ipt-node-archive" "${common[@]}" --log-level info --config "$W/archive.yaml"
field_start bridge timeout 150 "$bin/ipt-bridge" "${common[@]}" --log-level info --config "$W/bridge.yaml"
field_wait 10 test -e "$W/disk/bridge.sqlite" || fail "the bridge did not create its store"
sleep 1
dd if=/dev/zero of="$W/disk/filler" bs=64k 2>/dev/null   # until ENOSPC
field_log "tmpfs filled: $(df -k "$W/disk" | awk 'NR==2 {print $4}') kB free"
field_start node timeout 150 "$bin/ipt-node-sim" "${common[@]}" --log-level info --config "$W/node.yaml"
field_wait 10 test -e "$W/modem" || fail "node sim did not create its modem pty"
field_wait 30 grep -q "bridge: store failing .* while storing a data chunk: .*full" "$W/bridge.log" ||
  fail "the bridge never said it cannot store (disk full)"
initial=$(node_created "$W/node.store")
sleep 8   # several node resends (ack timeout 3 s) into the full store
kill -0 "$(field_pid bridge)" 2>/dev/null || fail "the bridge exited on a full disk ($(tail -n 2 "$W/bridge.log"))"
field_log "ok   the bridge stays up on a full disk"
[ "$(node_stored "$W/node.store")" -eq "$initial" ] || fail "the node deleted readings while the bridge could not keep them"
[ "$(archive_count "$W/archive.sqlite")" -eq 0 ] || fail "the archive got readings the bridge could not keep"
field_log "ok   nothing published or acknowledged: the node still holds all $initial readings"
rm -f "$W/disk/filler"
field_log "filler removed"
field_wait 60 all_delivered "$W/node.store" "$W/archive.sqlite" || fail "not everything delivered within 60 s of space returning"
grep -q "bridge: store works again" "$W/bridge.log" && field_log "ok   the bridge says its store works again" || fail "no recovery line"
check_exactly_once "$W/node.store" "$W/archive.sqlite" || fail "readings not exactly once"
echo "bridge disk full: PASS"
