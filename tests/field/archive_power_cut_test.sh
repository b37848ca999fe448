#!/usr/bin/env bash
# Tier 4, no root: a power cut of the node archive right after it acknowledged readings.
# ipt-node-sim (serial modem pty) -> ipt-bridge -> DDS -> ipt-node-archive, the archive traced by
# strace (pwrite64/fsync/fdatasync on its files). Once it has acknowledged a few chunks it is
# killed (SIGKILL). A power cut keeps only what reached the disk: the page cache is lost, so the
# crash-consistent copy of the archive is its main file plus the -wal cut to the last byte written
# before the WAL's last fsync/fdatasync (SQLite appends WAL frames with pwrite64 and, with
# synchronous=FULL, syncs the WAL in every COMMIT; with NORMAL it syncs only at a checkpoint, so
# this copy would hold none of the acknowledged readings: sqlite3.c, walFrames/sqlite3WalFrames,
# "WAL_SYNC_FLAGS" and the PRAGMA synchronous documentation). The copy is opened with sqlite3 and
# every reading the node deleted (it deletes only what the bridge acked down, which the bridge
# does only on the archive's NodeDataAck: bridge dds.required_acker) must be in it with its
# record id, time and values as the node stored them (the node store's "R id taken_s vwc temp
# conductivity" codes, radio/frame.hpp SoilCodes steps).
#   archive_power_cut_test.sh BIN_DIR PROFILES DOMAIN
set -u
bin=${1:?}; profiles=${2:?}; domain=${3:?}
here=$(cd "$(dirname "$0")" && pwd)
for tool in strace sqlite3; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool not installed (tests/packages.txt lists it)"; exit 77; }
done
strace -qq -o /dev/null true 2>/dev/null || { echo "SKIP: ptrace not permitted here (strace cannot trace)"; exit 77; }
FIELD_WORK=$(mktemp -d /tmp/ipt-field-power-cut-XXXXXX)
source "$here/lib.sh"
trap 'field_cleanup; rm -rf "$FIELD_WORK"' EXIT
trap 'exit 1' INT TERM
common=(--profiles "$profiles" --domain "$domain")
W=$FIELD_WORK

field_lossless_link_configs "$W" 12 5 4 "$W/archive.sqlite"

fail() { field_log "FAIL: $*"; tail -n 15 "$W"/*.log >&2; echo "archive power cut: FAIL"; exit 1; }

field_start node timeout 120 "$bin/ipt-node-sim" "${common[@]}" --log-level info --config "$W/node.yaml"
field_wait 10 test -e "$W/modem" || fail "node sim did not create its modem pty"
field_wait 10 grep -q '^R ' "$W/node.store" || fail "node sim stored no history"
sleep 0.5
cp "$W/node.store" "$W/node.initial"   # nothing can be deleted yet: no bridge runs
initial=$(node_stored "$W/node.initial")
field_log "node holds $initial readings"

field_start archive timeout 120 strace -f -qq -y -s 0 -e trace=pwrite64,write,fsync,fdatasync \
  -o "$W/archive.strace" "$bin/ipt-node-archive" "${common[@]}" --log-level debug --config "$W/archive.yaml"
field_start bridge timeout 120 "$bin/ipt-bridge" "${common[@]}" --log-level info --config "$W/bridge.yaml"

# The power cut, right after the archive's third acknowledgement is logged (the log line follows
# the DDS write of the ack, which follows the COMMIT).
field_wait 60 bash -c "[ \$(grep -c 'acknowledged\$' '$W/archive.log') -ge 3 ]" ||
  fail "the archive acknowledged fewer than 3 chunks in 60 s"
tracer=$(pgrep -P "$(field_pid archive)" | head -n 1)
archive_pid=$(pgrep -P "$tracer" | head -n 1)
[ -n "$archive_pid" ] || fail "archive process not found under strace"
kill -KILL "$archive_pid"
field_wait 5 bash -c "! kill -0 $archive_pid 2>/dev/null" || fail "archive survived SIGKILL"
acks=$(grep -c 'acknowledged$' "$W/archive.log")
field_log "archive killed after $acks acknowledgements logged"
# The copy as the disk held it: the files are not written any more (the writer is dead).
cp "$W/archive.sqlite" "$W/cut.sqlite"
wal_size=$(stat -c %s "$W/archive.sqlite-wal" 2>/dev/null || echo 0)
read -r synced syncs writes db_after < <(awk -v wal="$W/archive.sqlite-wal>" -v db="$W/archive.sqlite>" '
  # strace -y: pwrite64(7</path/archive.sqlite-wal>, ""..., LEN, OFFSET) = LEN
  /pwrite64\(/ && index($0, wal) {
    if (match($0, /, [0-9]+, [0-9]+\) = [0-9]+/)) {
      split(substr($0, RSTART + 2, RLENGTH - 2), a, /[,)= ]+/); end = a[1] + a[2]
      if (end > written) written = end; ++writes; wal_started = 1
    }
  }
  /pwrite64\(/ && index($0, db) && wal_started { ++db_after }
  /(fsync|fdatasync)\(/ && index($0, wal) && / = 0$/ { synced = written; ++syncs }
  END { printf "%d %d %d %d\n", synced, syncs, writes, db_after }' "$W/archive.strace")
field_log "WAL: $wal_size bytes on file, $writes frame writes, $syncs syncs, $synced bytes synced"
[ "$db_after" -eq 0 ] || fail "the archive wrote its main file after the WAL began (a checkpoint): this model of the cut does not cover it"
head -c "$synced" "$W/archive.sqlite-wal" > "$W/cut.sqlite-wal"

# Let the bridge pass on the acks it already had, then stop the node: its store is final.
sleep 5
field_stop bridge TERM
field_stop node TERM
comm -23 <(awk '$1=="R"{print $2}' "$W/node.initial" | sort) <(awk '$1=="R"{print $2}' "$W/node.store" | sort) \
  > "$W/deleted"
deleted=$(wc -l < "$W/deleted")
field_log "the node deleted $deleted of its $initial readings after acks"
[ "$deleted" -ge 1 ] || fail "the node deleted nothing: no acknowledged reading to check"

{
  echo "CREATE TEMP TABLE node(record_id INTEGER PRIMARY KEY, taken_s INTEGER, vwc INTEGER, temperature INTEGER, conductivity INTEGER);"
  echo "CREATE TEMP TABLE deleted(record_id INTEGER PRIMARY KEY);"
  awk '$1=="R"{printf "INSERT INTO node VALUES(%d,%d,%d,%d,%d);\n", $2, $3, $4, $5, $6}' "$W/node.initial"
  awk '{printf "INSERT INTO deleted VALUES(%d);\n", $1}' "$W/deleted"
  # Missing, or different from what the node stored (the SoilCodes steps: 0.6/4095, 0.02 K from
  # 243.15 K, 0.001 S/m), for every deleted reading.
  cat <<'SQL'
SELECT d.record_id, CASE WHEN r.record_id IS NULL THEN 'missing' ELSE 'altered' END
FROM deleted d JOIN node n USING(record_id) LEFT JOIN readings r ON r.node='node-1' AND r.record_id=d.record_id
WHERE r.record_id IS NULL OR r.taken_ns != n.taken_s * 1000000000
   OR abs(r.vwc - n.vwc * 0.6 / 4095.0) > 1e-9 OR abs(r.temperature_k - (243.15 + n.temperature * 0.02)) > 1e-9
   OR abs(r.conductivity_s_m - n.conductivity * 0.001) > 1e-9;
SQL
} > "$W/check.sql"
tables=$(sqlite3 "$W/cut.sqlite" "SELECT COUNT(*) FROM sqlite_master WHERE name='readings'" 2>&1) ||
  fail "sqlite3 could not open the crash-consistent copy: $tables"
[ "$tables" = 1 ] || fail "the copy has no readings table (no commit reached the disk): all $deleted readings the node deleted are lost"
bad=$(sqlite3 "$W/cut.sqlite" < "$W/check.sql" 2>&1) || fail "sqlite3 could not check the copy: $bad"
present=$(sqlite3 "$W/cut.sqlite" "SELECT COUNT(*) FROM readings")
field_log "crash-consistent copy holds $present readings"
[ -z "$bad" ] || fail "readings the node deleted are not in the archive as it was on disk: $(echo "$bad" | tr '\n' ' ')"
[ "$(sqlite3 "$W/cut.sqlite" 'PRAGMA integrity_check')" = ok ] || fail "the copy fails PRAGMA integrity_check"
echo "archive power cut: PASS ($deleted deleted readings all on disk, $present in the copy, $syncs WAL syncs)"
