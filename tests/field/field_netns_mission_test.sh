#!/usr/bin/env bash
# Tier 4, root only: a full recharge mission with data collection across the field namespaces
# (tests/field/netns_lib.sh). vehicle: ipt-sensor (sim), ipt-estimator, ipt-mission
# (collect.bridge=true); gantry: ipt-actuator (sim); gateway: ipt-node-sim (IPT plant at the hidden
# receiver, serial modem pty) + ipt-bridge; fleet: fastdds discovery + ipt-node-archive, and
# ipt-missionctl sending MISSION_RECHARGE. Multicast is dropped everywhere; QoS from
# set "field" of deploy/qos/profiles.xml. Run A without loss (node-1), run B with 30 % of packets dropped on
# the gateway link (node-2, same seeded store); before each, the gateway's node sim and bridge
# are given (up to 90 s) to discover the vehicle and the fleet, as on a site where the gateway is
# up long before a vehicle comes. Checks: both missions DONE, every stored reading of
# each node in the archive exactly once, and duration(B) <= 1.5 x duration(A). Run C (node-3, or node-(2 PAIRS + 1), 30 %
# loss): the bridge is killed (SIGKILL) and restarted as the mission starts, then the gateway link
# is cut for 60 s: the mission must end DONE or FAILED with an error text (never hang), and once
# the link is back every reading of node-3 must still reach the archive exactly once.
# Exits 77 (ctest SKIP) without root/netns/iptables or when the mission components are not built.
#   field_netns_mission_test.sh BIN_DIR PROFILES DOMAIN [PAIRS]
# PAIRS (default 1) repeats runs A and B that many times (nodes 1..2*PAIRS), each pair checked the
# same way, and prints every ratio: the figures of docs/field-link.md come from PAIRS=8.
set -u
bin=${1:?}; field_profiles=${2:?}; DOMAIN=${3:?}; pairs=${4:-1}
case "$pairs" in [1-9]|10) ;; *) echo "PAIRS must be 1..10, not '$pairs'"; exit 64 ;; esac
life=$(( 400 + 60 * pairs ))   # seconds any long-lived process may live (a safety net; cleanup stops them)
c=$(( 2 * pairs + 1 ))         # radio id of run C
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
source "$here/lib.sh"
source "$here/netns_lib.sh"
netns_require
for exe in ipt-actuator ipt-sensor ipt-estimator ipt-mission ipt-missionctl ipt-bridge ipt-node-sim ipt-node-archive; do
  [ -x "$bin/$exe" ] || netns_skip "$exe not built"
done
netns_init
FIELD_WORK=$(mktemp -d /tmp/ipt-field-mission-XXXXXX)
trap 'field_cleanup; netns_teardown; [ "${KEEP:-0}" = 1 ] || rm -rf "$FIELD_WORK"' EXIT
trap 'exit 1' INT TERM
netns_setup
netns_loss 0
profiles="$FIELD_WORK/profiles.xml"
netns_profiles "$field_profiles" "$profiles"
common=(--profiles "$profiles" --qos-set field --domain "$DOMAIN" --log-level info)
cfg="$root/deploy/configs"
rx=0.55; ry=0.30

node_yaml() {  # radio id
  cat > "$FIELD_WORK/node$1.yaml" <<YAML
node: {radio_id: $1}
vehicle: {state_timeout_s: 5}
store: {path: $FIELD_WORK/node$1.store, history_days: 20, interval_s: 21600}
radio:
  duty_cycle: 0.5
  uplink: {p_good_to_bad: 0.05, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.6}
  downlink: {p_good_to_bad: 0.05, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.6}
upload: {report_period_s: 1, ack_timeout_s: 3, window_chunks: 6, min_rectified_voltage_v: 0.5}
transport: {backend: serial, serial_link: $FIELD_WORK/modem$1}
plant: {model: physics, receiver_x_m: $rx, receiver_y_m: $ry, distal_m: 0.20}
sim: {seed: 31}
YAML
}
for id in $(seq 1 "$c"); do node_yaml "$id"; done
cat > "$FIELD_WORK/archive.yaml" <<YAML
archive: {path: $FIELD_WORK/archive.sqlite, acker_id: fleet-archive}
YAML
bridge_yaml() {
  cat > "$FIELD_WORK/bridge$1.yaml" <<YAML
store: {path: $FIELD_WORK/bridge.sqlite}
transport: {backend: serial, serial_port: $FIELD_WORK/modem$1}
dds: {republish_s: 3, required_acker: fleet-archive}
YAML
}
for id in $(seq 1 "$c"); do bridge_yaml "$id"; done

field_start discovery ip netns exec "$(ns fleet)" timeout "$life" fastdds discovery -i 0 -l "${NETNS_ADDR[fleet]}" -p 11811
sleep 1
field_start archive ip netns exec "$(ns fleet)" timeout "$life" "$bin/ipt-node-archive" "${common[@]}" --config "$FIELD_WORK/archive.yaml"
field_start actuator ip netns exec "$(ns gantry)" timeout "$life" "$bin/ipt-actuator" "${common[@]}" --config "$cfg/actuator-sim.yaml"
field_start sensor ip netns exec "$(ns vehicle)" timeout "$life" "$bin/ipt-sensor" "${common[@]}" --config "$cfg/sensor-sim.yaml" \
    --set plant.receiver_x_m=$rx --set plant.receiver_y_m=$ry
field_start estimator ip netns exec "$(ns vehicle)" timeout "$life" "$bin/ipt-estimator" "${common[@]}" --config "$cfg/estimator.yaml"
field_start mission ip netns exec "$(ns vehicle)" timeout "$life" "$bin/ipt-mission" "${common[@]}" --config "$cfg/mission.yaml" \
    --set collect.bridge=true

run_mission() {  # radio id, loss
  local id=$1 loss=$2 out="$FIELD_WORK/missionctl$1.out"
  netns_loss "$loss"
  field_start "node$id" ip netns exec "$(ns gateway)" timeout "$life" "$bin/ipt-node-sim" "${common[@]}" --config "$FIELD_WORK/node$id.yaml"
  field_wait 10 test -e "$FIELD_WORK/modem$id" || { field_log "node sim $id did not start"; field_stop "node$id" TERM; return 1; }
  field_start "bridge$id" ip netns exec "$(ns gateway)" timeout "$life" "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge$id.yaml"
  # The gateway's components are up long before a vehicle visits: wait until they have discovered
  # the vehicle and the fleet over the (lossy) link, so that the mission's duration measures the
  # mission, not Fast DDS discovery (its endpoint discovery repairs a loss with a fixed 1 s
  # heartbeat; at 30 % loss that alone can take tens of seconds).
  local t0=$SECONDS
  if ! field_wait 90 gateway_discovered "$id"; then
    field_log "run $id: gateway components did not discover the others"
    field_stop "bridge$id" TERM; field_stop "node$id" TERM
    return 1
  fi
  field_log "run $id: gateway components discovered the vehicle and the fleet after $(( SECONDS - t0 )) s"
  field_log "run $id: loss $loss on the gateway link, recharge of node-$id"
  in_ns fleet timeout 80 "$bin/ipt-missionctl" --profiles "$profiles" --qos-set field --domain "$DOMAIN" --log-level warn recharge --node "node-$id" \
      --truth "$rx,$ry" --timeout 70 --quiet > "$out" 2>&1
  local rc=$?
  field_wait 30 node_done "$id"
  field_stop "bridge$id" TERM
  field_stop "node$id" TERM
  return $rc
}
gateway_discovered() {  # radio id: node sim hears the gantry; bridge matched mission + archive both ways
  grep -q "GantryState of .* received" "$FIELD_WORK/node$1.log" &&
    grep -q "NodeData readers matched: 2" "$FIELD_WORK/bridge$1.log" &&
    grep -q "NodeDataAck writers matched: 2" "$FIELD_WORK/bridge$1.log"
}
# The archive is shared by both runs; per-node views for the exactly-once checks.
node_view() { sqlite3 "$FIELD_WORK/archive.sqlite" "SELECT COUNT(*) FROM readings WHERE node='node-$1'"; }
node_done() {
  local id=$1
  [ "$(node_stored "$FIELD_WORK/node$id.store")" -eq 0 ] && [ "$(node_view "$id")" -eq "$(node_created "$FIELD_WORK/node$id.store")" ]
}
check_node() {
  local id=$1 created got distinct lo hi
  created=$(node_created "$FIELD_WORK/node$id.store")
  read -r got distinct lo hi < <(sqlite3 -separator ' ' "$FIELD_WORK/archive.sqlite" \
      "SELECT COUNT(*), COUNT(DISTINCT record_id), MIN(record_id), MAX(record_id) FROM readings WHERE node='node-$id'")
  field_log "node-$id created $created readings, stores $(node_stored "$FIELD_WORK/node$id.store"); archive $got ($distinct distinct, ids $lo..$hi)"
  [ "$(node_stored "$FIELD_WORK/node$id.store")" -eq 0 ] && [ "$got" -eq "$created" ] && [ "$distinct" -eq "$created" ] &&
    [ "$lo" -eq 1 ] && [ "$hi" -eq "$created" ]
}
duration() { sed -n 's/^RESULT //p' "$1" | tail -n 1 | sed -n 's/.*"duration_s":\([0-9.e+-]*\).*/\1/p'; }
phase() { sed -n 's/^RESULT //p' "$1" | tail -n 1 | sed -n 's/.*"phase":"\([A-Z_]*\)".*/\1/p'; }

start=$(date +%s)
rc=0
for k in $(seq 1 "$pairs"); do
  run_mission $(( 2 * k - 1 )) 0 || rc=1
  run_mission $(( 2 * k )) 0.3 || rc=1
done
# Run C: bridge kill and a 60 s outage during the mission.
netns_loss 0.3
field_start "node$c" ip netns exec "$(ns gateway)" timeout "$life" "$bin/ipt-node-sim" "${common[@]}" --config "$FIELD_WORK/node$c.yaml"
field_wait 10 test -e "$FIELD_WORK/modem$c" || rc=1
field_start "bridge$c" ip netns exec "$(ns gateway)" timeout "$life" "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge$c.yaml"
field_log "run C: loss 0.3, recharge of node-$c with a bridge kill and a 60 s outage"
field_start missionctlC ip netns exec "$(ns fleet)" timeout 110 "$bin/ipt-missionctl" --profiles "$profiles" --qos-set field \
    --domain "$DOMAIN" --log-level warn recharge --node "node-$c" --truth "$rx,$ry" --timeout 100 --quiet
sleep 3
field_stop "bridge$c" KILL
field_start "bridge$c" ip netns exec "$(ns gateway)" timeout "$life" "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge$c.yaml"
sleep 2
netns_cut on
field_log "run C: bridge restarted, link cut; archive holds $(node_view "$c") readings of node-$c"
sleep 60
netns_cut off
field_log "run C: link back; archive holds $(node_view "$c") readings of node-$c"
wait "$(field_pid missionctlC)"; rcC=$?
field_wait 60 node_done "$c"
pC=$(phase "$FIELD_WORK/missionctlC.log")
errC=$(sed -n 's/^RESULT //p' "$FIELD_WORK/missionctlC.log" | tail -n 1 | sed -n 's/.*"error_text":"\([^"]*\)".*/\1/p')
field_log "run C: mission ended ${pC:-?} (missionctl exit $rcC)${errC:+: $errC}"
case "$pC" in DONE) ;; FAILED) [ -n "$errC" ] || rc=1 ;; *) rc=1 ;; esac
check_node "$c" || rc=1
ratios=""
for k in $(seq 1 "$pairs"); do
  a=$(( 2 * k - 1 )); b=$(( 2 * k ))
  da=$(duration "$FIELD_WORK/missionctl$a.out"); db=$(duration "$FIELD_WORK/missionctl$b.out")
  pa=$(phase "$FIELD_WORK/missionctl$a.out"); pb=$(phase "$FIELD_WORK/missionctl$b.out")
  field_log "pair $k: mission without loss (node-$a): ${pa:-?} in ${da:-?} s; with 30 % loss on the gateway link (node-$b): ${pb:-?} in ${db:-?} s"
  [ "$pa" = DONE ] && [ "$pb" = DONE ] || rc=1
  check_node "$a" || rc=1
  check_node "$b" || rc=1
  if [ -n "$da" ] && [ -n "$db" ]; then
    ratio=$(awk -v a="$da" -v b="$db" 'BEGIN{printf "%.2f", b/a}')
    field_log "pair $k: duration ratio (loss / no loss) = $ratio (target <= 1.5)"
    ratios="$ratios $ratio"
    awk -v r="$ratio" 'BEGIN{exit !(r <= 1.5)}' || rc=1
  else
    rc=1
  fi
done
field_log "duration ratios of $pairs pair(s):$ratios"
field_log "total $(( $(date +%s) - start )) s"
[ $rc -eq 0 ] && echo "field netns mission: PASS" || { echo "field netns mission: FAIL"; cat "$FIELD_WORK"/missionctl*.out; tail -n 15 "$FIELD_WORK"/*.log; }
exit $rc
