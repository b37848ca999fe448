#!/usr/bin/env bash
# Tier 4, root only: the field link across network namespaces (tests/field/netns_lib.sh) on the
# documented path: vehicle, gantry, gateway, fleet joined by veth pairs and a bridge, multicast
# dropped everywhere, 30 % of packets dropped on the gateway's link (iptables statistic, each
# direction), deploy/site.env as shipped (per-namespace state and log folders), and on each host
# `ipt-launch deploy/field-sim.yaml --host H --site ...` as docs/field-link.md says: the fleet
# runs its discovery server and ipt-node-archive (--only), the gateway ipt-node-sim (with this
# test's node config via --config-for: no vehicle, so it uploads unpowered) and ipt-bridge.
# During the upload the bridge is killed (SIGKILL; ipt-launch restarts it), then the gateway link
# is cut completely for OUTAGE_S (default 60) seconds. Every reading must reach the archive
# exactly once. Exits 77 (ctest SKIP) without root, ip netns or iptables statistic. Everything it
# creates is removed on exit, also on failure.
#   field_netns_test.sh BIN_DIR TAG [OUTAGE_S]
set -u
bin=$(cd "${1:?}" && pwd); DOMAIN=${2:?}; outage_s=${3:-60}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
source "$here/lib.sh"
source "$here/netns_lib.sh"
netns_require
[ -x "$bin/ipt-launch" ] || netns_skip "ipt-launch not built"
netns_use_site "$root"
netns_init
unset IPT_DS_ADDRESS   # from the site file only
FIELD_WORK=$(mktemp -d /tmp/ipt-field-netns-XXXXXX)
trap 'field_cleanup; netns_teardown; [ "${KEEP:-0}" = 1 ] || rm -rf "$FIELD_WORK"' EXIT
trap 'exit 1' INT TERM
netns_setup
netns_loss 0.3
field_log "namespaces up: ${NETNS_HOSTS[*]} on $NETNS_NET.0/24; 30 % loss on the gateway link"
for h in fleet gateway; do
  install -D -m 0644 "$root/deploy/site.env" "$FIELD_WORK/$h/etc/site.env"
  netns_site_folders "$h"
done

cat > "$FIELD_WORK/node.yaml" <<YAML
node: {radio_id: 1}
store: {path: node-1.store, history_days: 30, interval_s: 21600}
radio:
  duty_cycle: 0.2
  uplink: {p_good_to_bad: 0.05, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.6}
  downlink: {p_good_to_bad: 0.05, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.6}
upload: {report_period_s: 3, ack_timeout_s: 5, window_chunks: 6}
transport: {backend: serial, serial_link: lora-modem}
plant: {model: fixed, fixed_v: 0}
sim: {seed: 21}
YAML
node_store="$FIELD_WORK/gateway/state/node-1.store"   # the manifest's --set store.path wins over the config
archive="$FIELD_WORK/fleet/state/node-archive.sqlite"
bridge_db="$FIELD_WORK/gateway/state/bridge.sqlite"
launch() {  # name host ipt-launch-arguments...
  local name=$1 h=$2; shift 2
  field_start "$name" ip netns exec "$(ns "$h")" timeout 175 "$bin/ipt-launch" "$root/deploy/field-sim.yaml" --host "$h" \
      --site "$FIELD_WORK/$h/etc/site.env" "$@"
}

start=$(date +%s)
launch fleet fleet --only discovery,node-archive
launch gateway gateway --config-for "node-sim=$FIELD_WORK/node.yaml"

count() { archive_count "$archive"; }
field_wait 60 bash -c "[ \$(sqlite3 $archive 'SELECT COUNT(*) FROM readings' 2>/dev/null || echo 0) -ge 10 ]" ||
  { field_log "no data reached the fleet in 60 s"; tail -n 15 "$FIELD_WORK"/*.log; exit 1; }
t_first=$(( $(date +%s) - start ))
bpid=$(netns_launched_pid "$FIELD_WORK/gateway.log" bridge)
field_log "first data at the fleet after ${t_first} s; archive $(count): killing the bridge (pid $bpid, SIGKILL)"
kill -KILL "$bpid"
field_wait 15 bash -c "[ \$(grep -c 'started bridge (pid' '$FIELD_WORK/gateway.log') -ge 2 ]" ||
  { field_log "ipt-launch did not restart the bridge"; exit 1; }
sleep 6
before=$(count)
field_log "archive $before: cutting the gateway link for ${outage_s} s"
netns_cut on
sleep "$outage_s"
during=$(count)
held=$(sqlite3 "$bridge_db" "SELECT COUNT(*) FROM records WHERE acked_ns=0" 2>/dev/null || echo "?")
netns_cut off
field_log "link back: archive $during (was $before), the bridge holds $held unacknowledged readings in custody"
t_restore=$(date +%s)
field_wait 100 all_delivered "$node_store" "$archive" ||
  field_log "not everything delivered within 100 s of the link coming back"
t_done=$(( $(date +%s) - t_restore ))
field_stop gateway TERM
rc=0
check_exactly_once "$node_store" "$archive" || rc=1
[ "$during" -le "$before" ] || field_log "note: $((during - before)) readings crossed during the outage"
field_log "recovered ${t_done} s after the outage; total $(( $(date +%s) - start )) s"
grep -h 'bridge: frames\|archive: readings' "$FIELD_WORK"/*/log/*.log | tail -n 2 >&2
[ $rc -eq 0 ] && echo "field netns: PASS" || { echo "field netns: FAIL"; tail -n 25 "$FIELD_WORK"/*.log "$FIELD_WORK"/*/log/*.log; }
exit $rc
