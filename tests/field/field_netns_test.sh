#!/usr/bin/env bash
# Tier 4, root only: the field deployment across network namespaces (tests/field/netns_lib.sh):
# vehicle, gantry, gateway, fleet joined by veth pairs and a bridge; multicast dropped everywhere;
# 30 % of packets dropped on the gateway's link (iptables statistic, each direction); discovery
# only through `fastdds discovery` on the fleet host; QoS: set "field" of deploy/qos/profiles.xml.
# The gateway runs ipt-node-sim (serial modem pty) and ipt-bridge; the fleet runs ipt-node-archive.
# During the upload the bridge is killed (SIGKILL) and restarted, then the gateway link is cut
# completely for OUTAGE_S (default 60) seconds. Every reading must reach the archive exactly once.
# Exits 77 (ctest SKIP) without root, ip netns or iptables statistic. Everything it creates is
# removed on exit, also on failure.
#   field_netns_test.sh BIN_DIR FIELD_PROFILES DOMAIN [OUTAGE_S]
set -u
bin=${1:?}; field_profiles=${2:?}; DOMAIN=${3:?}; outage_s=${4:-60}
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"
source "$here/netns_lib.sh"
netns_require
netns_init
FIELD_WORK=$(mktemp -d /tmp/ipt-field-netns-XXXXXX)
trap 'field_cleanup; netns_teardown; [ "${KEEP:-0}" = 1 ] || rm -rf "$FIELD_WORK"' EXIT
trap 'exit 1' INT TERM
netns_setup
netns_loss 0.3
field_log "namespaces up: ${NETNS_HOSTS[*]} on $NETNS_NET.0/24; 30 % loss on the gateway link"

profiles="$FIELD_WORK/profiles.xml"
netns_profiles "$field_profiles" "$profiles"
common=(--profiles "$profiles" --qos-set field --domain "$DOMAIN" --log-level info)

cat > "$FIELD_WORK/node.yaml" <<YAML
node: {radio_id: 1}
store: {path: $FIELD_WORK/node.store, history_days: 30, interval_s: 21600}
radio:
  duty_cycle: 0.2
  uplink: {p_good_to_bad: 0.05, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.6}
  downlink: {p_good_to_bad: 0.05, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.6}
upload: {report_period_s: 3, ack_timeout_s: 5, window_chunks: 6}
transport: {backend: serial, serial_link: $FIELD_WORK/modem}
plant: {model: fixed, fixed_v: 0}
sim: {seed: 21}
YAML
cat > "$FIELD_WORK/bridge.yaml" <<YAML
store: {path: $FIELD_WORK/bridge.sqlite}
transport: {backend: serial, serial_port: $FIELD_WORK/modem}
dds: {republish_s: 3, required_acker: fleet-archive}
YAML
cat > "$FIELD_WORK/archive.yaml" <<YAML
archive: {path: $FIELD_WORK/archive.sqlite, acker_id: fleet-archive}
YAML

start=$(date +%s)
field_start discovery ip netns exec "$(ns fleet)" timeout 175 fastdds discovery -i 0 -l "${NETNS_ADDR[fleet]}" -p 11811
sleep 1
field_start archive ip netns exec "$(ns fleet)" timeout 175 "$bin/ipt-node-archive" "${common[@]}" --config "$FIELD_WORK/archive.yaml"
field_start node ip netns exec "$(ns gateway)" timeout 175 "$bin/ipt-node-sim" "${common[@]}" --config "$FIELD_WORK/node.yaml"
field_wait 10 test -e "$FIELD_WORK/modem" || { field_log "node sim did not start"; cat "$FIELD_WORK/node.log"; exit 1; }
field_start bridge ip netns exec "$(ns gateway)" timeout 175 "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge.yaml"

count() { archive_count "$FIELD_WORK/archive.sqlite"; }
field_wait 60 bash -c "[ \$(sqlite3 $FIELD_WORK/archive.sqlite 'SELECT COUNT(*) FROM readings' 2>/dev/null || echo 0) -ge 10 ]" ||
  { field_log "no data reached the fleet in 60 s"; tail -n 15 "$FIELD_WORK"/*.log; exit 1; }
t_first=$(( $(date +%s) - start ))
field_log "first data at the fleet after ${t_first} s; archive $(count): killing the bridge (SIGKILL)"
field_stop bridge KILL
sleep 3
field_start bridge ip netns exec "$(ns gateway)" timeout 175 "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge.yaml"
sleep 6
before=$(count)
field_log "archive $before: cutting the gateway link for ${outage_s} s"
netns_cut on
sleep "$outage_s"
during=$(count)
held=$(sqlite3 "$FIELD_WORK/bridge.sqlite" "SELECT COUNT(*) FROM records WHERE acked_ns=0" 2>/dev/null || echo "?")
netns_cut off
field_log "link back: archive $during (was $before), the bridge holds $held unacknowledged readings in custody"
t_restore=$(date +%s)
field_wait 100 all_delivered "$FIELD_WORK/node.store" "$FIELD_WORK/archive.sqlite" ||
  field_log "not everything delivered within 100 s of the link coming back"
t_done=$(( $(date +%s) - t_restore ))
field_stop node TERM
rc=0
check_exactly_once "$FIELD_WORK/node.store" "$FIELD_WORK/archive.sqlite" || rc=1
[ "$during" -le "$before" ] || field_log "note: $((during - before)) readings crossed during the outage"
field_log "recovered ${t_done} s after the outage; total $(( $(date +%s) - start )) s"
grep -h 'bridge: frames\|archive: readings' "$FIELD_WORK"/*.log | tail -n 2 >&2
[ $rc -eq 0 ] && echo "field netns: PASS" || { echo "field netns: FAIL"; tail -n 25 "$FIELD_WORK"/*.log; }
exit $rc
