#!/usr/bin/env bash
# Tier 4, root only: the field deployment across network namespaces. Four "hosts" (vehicle,
# gantry, gateway, fleet), each a namespace with one veth into a bridge; multicast dropped
# everywhere; 30 % of packets dropped on the gateway's link (iptables statistic, each direction);
# discovery only through `fastdds discovery` on the fleet host; QoS from deploy/qos/field-profiles.xml.
# The gateway runs ipt-node-sim (serial modem pty) and ipt-bridge; the fleet runs ipt-node-archive.
# During the upload the bridge is killed (SIGKILL) and restarted, then the gateway link is cut
# completely for OUTAGE_S (default 60) seconds. Every reading must reach the archive exactly once.
# Skips (exit 0 with a message; ctest SKIP_RETURN_CODE 77 when run by ctest) without root, ip netns
# or iptables statistic. Everything it creates is removed on exit, also on failure.
#   field_netns_test.sh BIN_DIR FIELD_PROFILES DOMAIN [OUTAGE_S]
set -u
bin=${1:?}; field_profiles=${2:?}; domain=${3:?}; outage_s=${4:-60}
here=$(cd "$(dirname "$0")" && pwd)
skip() { echo "SKIP field_netns: $*"; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "needs root (CI runs as root)"
command -v ip >/dev/null && ip netns list >/dev/null 2>&1 || skip "ip netns unavailable"
command -v iptables >/dev/null || skip "iptables not installed"
command -v fastdds >/dev/null || skip "fastdds (fastdds-tools) not installed"

FIELD_WORK=$(mktemp -d /tmp/ipt-field-netns-XXXXXX)
source "$here/lib.sh"
tag="ipf${domain}"                 # short: interface names are at most 15 characters
br="${tag}br"
net="10.177.${domain}"
hosts=(vehicle gantry gateway fleet)
declare -A addr=([vehicle]=$net.1 [gantry]=$net.2 [gateway]=$net.3 [fleet]=$net.4)
ns() { echo "${tag}-$1"; }

netns_cleanup() {
  field_cleanup
  for h in "${hosts[@]}"; do ip netns del "$(ns "$h")" 2>/dev/null; done
  for h in "${hosts[@]}"; do ip link del "${tag}${h:0:3}" 2>/dev/null; done
  ip link del "$br" 2>/dev/null
  [ "${KEEP:-0}" = 1 ] || rm -rf "$FIELD_WORK"
}
trap netns_cleanup EXIT
trap 'exit 1' INT TERM
netns_cleanup 2>/dev/null; FIELD_WORK=$(mktemp -d /tmp/ipt-field-netns-XXXXXX)

ip link add "$br" type bridge || skip "cannot create a bridge device"
ip link set "$br" up
for h in "${hosts[@]}"; do
  n=$(ns "$h"); host_if="${tag}${h:0:3}"
  ip netns add "$n"
  ip link add "$host_if" type veth peer name eth0 netns "$n"
  ip link set "$host_if" master "$br" up
  ip -n "$n" addr add "${addr[$h]}/24" dev eth0
  ip -n "$n" link set eth0 up
  ip -n "$n" link set lo up
  # No multicast on the field network.
  ip netns exec "$n" iptables -A OUTPUT -d 224.0.0.0/4 -j DROP
  ip netns exec "$n" iptables -A INPUT -d 224.0.0.0/4 -j DROP
done
gw=$(ns gateway)
ip netns exec "$gw" iptables -A INPUT -i eth0 -m statistic --mode random --probability 0.3 -j DROP ||
  skip "iptables statistic match unavailable"
ip netns exec "$gw" iptables -A OUTPUT -o eth0 -m statistic --mode random --probability 0.3 -j DROP
if command -v ping >/dev/null; then
  ip netns exec "$(ns vehicle)" ping -c1 -W2 "${addr[fleet]}" >/dev/null || { field_log "namespaces cannot reach each other"; exit 1; }
fi
field_log "namespaces up: ${hosts[*]} on $net.0/24 via $br; 30 % loss on the gateway link"

profiles="$FIELD_WORK/field-profiles.xml"
sed "s/10\.77\.0\.4/${addr[fleet]}/" "$field_profiles" > "$profiles"
common=(--profiles "$profiles" --domain "$domain" --log-level info)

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
in_ns() { local h=$1; shift; ip netns exec "$(ns "$h")" "$@"; }

start=$(date +%s)
field_start discovery in_ns fleet timeout 175 fastdds discovery -i 0 -l "${addr[fleet]}" -p 11811
sleep 1
field_start archive in_ns fleet timeout 175 "$bin/ipt-node-archive" "${common[@]}" --config "$FIELD_WORK/archive.yaml"
field_start node in_ns gateway timeout 175 "$bin/ipt-node-sim" "${common[@]}" --config "$FIELD_WORK/node.yaml"
field_wait 10 test -e "$FIELD_WORK/modem" || { field_log "node sim did not start"; cat "$FIELD_WORK/node.log"; exit 1; }
field_start bridge in_ns gateway timeout 175 "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge.yaml"

count() { archive_count "$FIELD_WORK/archive.sqlite"; }
field_wait 60 bash -c "[ \$(sqlite3 $FIELD_WORK/archive.sqlite 'SELECT COUNT(*) FROM readings' 2>/dev/null || echo 0) -ge 10 ]" ||
  { field_log "no data reached the fleet in 60 s"; tail -n 15 "$FIELD_WORK"/*.log; exit 1; }
t_first=$(( $(date +%s) - start ))
field_log "first data at the fleet after ${t_first} s; archive $(count): killing the bridge (SIGKILL)"
field_stop bridge KILL
sleep 3
field_start bridge in_ns gateway timeout 175 "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge.yaml"
sleep 6
before=$(count)
field_log "archive $before: cutting the gateway link for ${outage_s} s"
ip netns exec "$gw" iptables -I INPUT 1 -i eth0 -j DROP
ip netns exec "$gw" iptables -I OUTPUT 1 -o eth0 -j DROP
sleep "$outage_s"
during=$(count)
held=$(sqlite3 "$FIELD_WORK/bridge.sqlite" "SELECT COUNT(*) FROM records WHERE acked_ns=0" 2>/dev/null || echo "?")
ip netns exec "$gw" iptables -D INPUT -i eth0 -j DROP
ip netns exec "$gw" iptables -D OUTPUT -o eth0 -j DROP
field_log "link back: archive $during (was $before), the bridge holds $held unacknowledged readings in custody"
t_restore=$(date +%s)
field_wait 100 all_delivered "$FIELD_WORK/node.store" "$FIELD_WORK/archive.sqlite" ||
  field_log "not everything delivered within 100 s of the link coming back"
t_done=$(( $(date +%s) - t_restore ))
field_stop node TERM
rc=0
check_exactly_once "$FIELD_WORK/node.store" "$FIELD_WORK/archive.sqlite" || rc=1
[ "$during" -le "$before" ] || field_log "note: $((during - before)) readings crossed during the outage (rules applied late?)"
field_log "recovered ${t_done} s after the outage; total $(( $(date +%s) - start )) s"
grep -h 'bridge: frames\|archive: readings' "$FIELD_WORK"/*.log | tail -n 2 >&2
[ $rc -eq 0 ] && echo "field netns: PASS" || { echo "field netns: FAIL"; tail -n 25 "$FIELD_WORK"/*.log; }
exit $rc
