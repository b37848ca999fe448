#!/usr/bin/env bash
# Tier 4, root (a small tmpfs): the node archive on a full disk (issue 12). ipt-node-sim (serial
# modem pty) -> ipt-bridge -> DDS -> ipt-node-archive whose SQLite file is on a 4 MB tmpfs that a
# filler file then fills up. Every commit fails with "database or disk is full": the archive must
# say so, stay up (no exit 70), acknowledge nothing (so the bridge keeps, and the node keeps, every
# reading), and once the filler is removed recover by itself: every reading in the archive exactly
# once, the node's store empty.
#   archive_disk_full_test.sh BIN_DIR PROFILES DOMAIN
set -u
bin=${1:?}; profiles=${2:?}; domain=${3:?}
here=$(cd "$(dirname "$0")" && pwd)
[ "$(id -u)" = 0 ] || { echo "SKIP: needs root (mount -t tmpfs)"; exit 77; }
command -v sqlite3 >/dev/null || { echo "SKIP: sqlite3 not installed"; exit 77; }
FIELD_WORK=$(mktemp -d /tmp/ipt-field-disk-full-XXXXXX)
source "$here/lib.sh"
W=$FIELD_WORK
field_small_disk "$W"
common=(--profiles "$profiles" --domain "$domain")
fail() { field_log "FAIL: $*"; tail -n 15 "$W"/*.log >&2; echo "archive disk full: FAIL"; exit 1; }

field_lossless_link_configs "$W" 13 2 3 "$W/disk/archive.sqlite"

field_start archive timeout 150 "$bin/ipt-node-archive" "${common[@]}" --log-level info --config "$W/archive.yaml"
field_wait 10 test -e "$W/disk/archive.sqlite" || fail "archive did not create its database"
sleep 1
dd if=/dev/zero of="$W/disk/filler" bs=64k 2>/dev/null   # until ENOSPC
field_log "tmpfs filled: $(df -k "$W/disk" | awk 'NR==2 {print $4}') kB free"
field_start node timeout 150 "$bin/ipt-node-sim" "${common[@]}" --log-level info --config "$W/node.yaml"
field_wait 10 test -e "$W/modem" || fail "node sim did not create its modem pty"
field_start bridge timeout 150 "$bin/ipt-bridge" "${common[@]}" --log-level info --config "$W/bridge.yaml"
field_wait 30 grep -q "archive: cannot store node-1 chunk .*full.*not acknowledged" "$W/archive.log" ||
  fail "the archive never said it cannot store (disk full)"
initial=$(node_created "$W/node.store")
# Backoff 0.5, 1, 2, 4, 8, 10, 10 ... s: the 10 s step comes after about 16 s of failing.
field_wait 40 grep -q "retrying in 10.0 s" "$W/archive.log" && field_log "ok   the retry backs off to 10 s" || fail "no backoff to 10 s in the log"
kill -0 "$(field_pid archive)" 2>/dev/null || fail "the archive exited on a full disk ($(tail -n 2 "$W/archive.log"))"
field_log "ok   the archive stays up on a full disk ($(grep -c 'cannot store' "$W/archive.log") failed commits logged)"
[ "$(node_stored "$W/node.store")" -eq "$initial" ] || fail "the node deleted readings while the archive could not store them"
field_log "ok   nothing acknowledged: the node still holds all $initial readings"
rm -f "$W/disk/filler"
field_log "filler removed"
field_wait 60 all_delivered "$W/node.store" "$W/disk/archive.sqlite" || fail "not everything delivered within 60 s of space returning"
grep -q "archive: storing again after" "$W/archive.log" && field_log "ok   the archive says it stores again" || fail "no recovery line"
check_exactly_once "$W/node.store" "$W/disk/archive.sqlite" || fail "readings not exactly once"
echo "archive disk full: PASS"
