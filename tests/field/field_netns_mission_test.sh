#!/usr/bin/env bash
# Tier 4, root only: the documented multi-host path, followed literally (issue 16). The lines of
# docs/field-link.md's "Try it with the twins" block (between "<!-- procedure: field-sim" and
# "<!-- /procedure -->") are read from the doc and run as written, each in the network namespace
# of its host (tests/field/netns_lib.sh: vehicle, gantry, gateway, fleet on one bridge, multicast
# dropped), with deploy/site.env as shipped (its addresses are the namespaces' addresses). A doc
# line that changes changes what this test runs; a block that loses or gains a line fails it.
# The only departures, all forced by four "hosts" sharing one file system and one binary tree:
# /etc/ipt/site.env is a per-host copy whose IPT_STATE_DIR and IPT_LOG_DIR point into this test's
# folder, deploy/ is this checkout's, and PATH starts with the build's bin folder.
#   run A  node-1, no loss: the doc's lines exactly (missionctl from the vehicle, the result read
#          from the fleet's JSON API with the doc's curl line)
#   run B  node-2, 30 % of packets dropped on the gateway link (the gateway's launcher restarted
#          with --arg for the node twin's radio id and store)
#   run C  node-3, 30 % loss; the bridge is SIGKILLed as the mission starts (ipt-launch restarts
#          it) and the gateway link is cut for 60 s: the mission ends DONE, or FAILED with an error
#          text; if FAILED, a second visit (the same missionctl line) must collect the rest.
# Checks: missions DONE in the fleet's JSON with records_collected in 1..(readings the node
# held), every reading in the archive exactly once and none left on the node, duration(B) <= 1.5 x
# duration(A), and 0 multicast packets counted in every namespace.
# Exits 77 (ctest SKIP) without root/netns/iptables/curl or when the components are not built.
#   field_netns_mission_test.sh BIN_DIR TAG [PAIRS]
# TAG (a number) names the namespaces and bridge; the DDS domain is the site file's. PAIRS
# (default 1) repeats runs A and B that many times (nodes 1..2*PAIRS) and prints every ratio.
set -u
bin=$(cd "${1:?}" && pwd); DOMAIN=${2:?}; pairs=${3:-1}
case "$pairs" in [1-9]|10) ;; *) echo "PAIRS must be 1..10, not '$pairs'"; exit 64 ;; esac
life=$(( 500 + 90 * pairs ))   # seconds any long-lived process may live (a safety net; cleanup stops them)
c=$(( 2 * pairs + 1 ))         # radio id of run C
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
doc="$root/docs/field-link.md"
source "$here/lib.sh"
source "$here/netns_lib.sh"
netns_require
command -v curl >/dev/null || netns_skip "curl not installed (tests/packages.txt)"
for exe in ipt-launch ipt-actuator ipt-sensor ipt-estimator ipt-mission ipt-missionctl ipt-bridge ipt-node-sim ipt-node-archive ipt-fleet; do
  [ -x "$bin/$exe" ] || netns_skip "$exe not built"
done
rc=0
fail() { field_log "FAIL: $*"; rc=1; }

# The site file as shipped decides the network: the fleet host is its IPT_DS_ADDRESS.
netns_use_site "$root"
netns_init
FIELD_WORK=$(mktemp -d /tmp/ipt-field-mission-XXXXXX)
trap 'field_cleanup; netns_teardown; [ "${KEEP:-0}" = 1 ] || rm -rf "$FIELD_WORK"' EXIT
trap 'exit 1' INT TERM
unset IPT_DS_ADDRESS   # from the site file only
netns_setup
netns_loss 0

# --- the doc's procedure ------------------------------------------------------------------------
mapfile -t steps < <(sed -n '/^<!-- procedure: field-sim/,/^<!-- \/procedure -->/p' "$doc" | grep -E '^[a-z]+\$ ')
shape=$(printf '%s\n' "${steps[@]}" | sed -E 's/^([a-z]+)\$ +([^ ]+( [^ ]+)?).*/\1 \2/' | tr '\n' ';')
want='all install -D;fleet ipt-launch deploy/field-sim.yaml;gateway ipt-launch deploy/field-sim.yaml;gantry ipt-launch deploy/field-sim.yaml;vehicle ipt-launch deploy/field-sim.yaml;vehicle ipt-missionctl --site;fleet curl -s;'
if [ "$shape" != "$want" ]; then
  field_log "docs/field-link.md's procedure block changed shape: '$shape' (this test expects '$want')"
  exit 1
fi
field_log "procedure from docs/field-link.md:"; printf '    %s\n' "${steps[@]}" >&2
step_host() { echo "${1%%\$ *}"; }
# The doc's command for `host`, with the departures of the header applied.
step_cmd() {  # line host
  local cmd=${1#*\$ }
  cmd=$(sed -E 's/^ +//; s/ +&$//' <<< "$cmd")
  cmd=${cmd//\/etc\/ipt\/site.env/$FIELD_WORK/$2/etc/site.env}
  sed -E "s#(^| )deploy/#\\1$root/deploy/#g" <<< "$cmd"
}
in_host() {  # host command...: runs the command line in the host's namespace, the build first on PATH
  local h=$1; shift
  ip netns exec "$(ns "$h")" env PATH="$bin:$PATH" bash -c "$*"
}
launch() {  # host [extra ipt-launch arguments]
  local h=$1 i; shift
  for i in 1 2 3 4; do [ "$(step_host "${steps[$i]}")" = "$h" ] && break; done
  field_start "launch-$h" ip netns exec "$(ns "$h")" env PATH="$bin:$PATH" timeout "$life" \
      bash -c "exec $(step_cmd "${steps[$i]}" "$h") $*"
}
missionctl() {  # node out-file [timeout of the wrapper]
  local cmd; cmd=$(step_cmd "${steps[5]}" vehicle)
  in_host vehicle "timeout ${3:-330} ${cmd//node-1/$1}" > "$2" 2>&1
}
fleet_json() {  # node out-file
  local cmd; cmd=$(step_cmd "${steps[6]}" fleet)
  in_host fleet "${cmd//node=node-1/node=$1}" > "$2" 2> "$2.err"
}
# "phase records_collected duration_s" of the fleet's newest mission in the JSON file.
fleet_fields() {
  python3 -c 'import json,sys
m = json.load(open(sys.argv[1]))["missions"]
print(*( (m[0]["phase"], m[0]["records_collected"], m[0]["duration_s"], m[0]["error_text"].replace(" ", "_") or "-") if m else ("NONE", -1, -1, "-")))' "$1" 2>/dev/null ||
    echo "BADJSON -1 -1 -"
}

# Step "all": the site file on every host (then the per-namespace folders).
for h in "${NETNS_HOSTS[@]}"; do
  in_host "$h" "$(step_cmd "${steps[0]}" "$h")" || { field_log "$h: '${steps[0]}' failed"; exit 1; }
  netns_site_folders "$h"
done
for h in fleet gateway gantry vehicle; do launch "$h"; done

state() { echo "$FIELD_WORK/$1/state"; }
log() { echo "$FIELD_WORK/$1/log/$2.log"; }
archive="$(state fleet)/node-archive.sqlite"
store() { echo "$(state gateway)/node-$1.store"; }
gateway_discovered() {  # node twin hears the gantry; the bridge matched the mission and the archive both ways
  grep -q "GantryState of .* received" "$(log gateway node-sim)" 2>/dev/null &&
    grep -Eq "NodeData readers matched: [2-9]" "$(log gateway bridge)" &&
    grep -Eq "NodeDataAck writers matched: [1-9]" "$(log gateway bridge)"
}
node_view() { sqlite3 "$archive" "SELECT COUNT(*) FROM readings WHERE node='node-$1'" 2>/dev/null || echo 0; }
node_done() { [ -e "$(store "$1")" ] && [ "$(node_stored "$(store "$1")")" -eq 0 ] && [ "$(node_view "$1")" -eq "$(node_created "$(store "$1")")" ]; }
check_node() {  # radio id: every reading in the archive exactly once, none left on the node
  local id=$1 created got distinct lo hi
  created=$(node_created "$(store "$id")")
  read -r got distinct lo hi < <(sqlite3 -separator ' ' "$archive" \
      "SELECT COUNT(*), COUNT(DISTINCT record_id), MIN(record_id), MAX(record_id) FROM readings WHERE node='node-$id'")
  field_log "node-$id created $created readings, stores $(node_stored "$(store "$id")"); archive $got ($distinct distinct, ids $lo..$hi)"
  [ "$(node_stored "$(store "$id")")" -eq 0 ] && [ "$got" -eq "$created" ] && [ "$distinct" -eq "$created" ] &&
    [ "$lo" -eq 1 ] && [ "$hi" -eq "$created" ]
}
# The gateway's twin for radio id N (node-1 is the manifest's own; others by --arg, as a user would).
gateway_for() {
  field_stop launch-gateway TERM
  rm -f "$(log gateway node-sim)" "$(log gateway bridge)"
  if [ "$1" = 1 ]; then launch gateway
  else launch gateway "--arg node-sim=--set=node.radio_id=$1 --arg node-sim=--set=store.path=node-$1.store"; fi
  # The gateway is up long before a vehicle visits: wait until its components have discovered the
  # vehicle and the fleet over the (lossy) link, so that the duration measures the mission, not
  # Fast DDS's endpoint discovery (repaired with a 1 s heartbeat; tens of seconds at 30 % loss).
  local t0=$SECONDS
  field_wait 120 gateway_discovered || { fail "node-$1: the gateway's components did not discover the others in 120 s"; return 1; }
  field_log "node-$1: gateway discovered the vehicle and the fleet after $(( SECONDS - t0 )) s"
}
visit() {  # radio id tag: the doc's missionctl line, then the doc's curl line; prints the fleet's fields
  local id=$1 tag=$2
  missionctl "node-$id" "$FIELD_WORK/missionctl-$tag.out"
  echo "missionctl exit $?" >> "$FIELD_WORK/missionctl-$tag.out"
  field_wait 30 node_done "$id" || true
  fleet_json "node-$id" "$FIELD_WORK/fleet-$tag.json" || field_log "run $tag: curl failed: $(cat "$FIELD_WORK/fleet-$tag.json.err")"
  read -r ph rec dur err < <(fleet_fields "$FIELD_WORK/fleet-$tag.json")
  field_log "run $tag (node-$id): fleet API says $ph, records_collected $rec, duration ${dur} s, error ${err}"
}

# Run A is the doc's node-1 gateway exactly; the first wait also covers the fleet starting.
ph=""; rec=""; dur=""; err=""
declare -A dur_of
for k in $(seq 1 "$pairs"); do
  for id in $(( 2 * k - 1 )) $(( 2 * k )); do
    if [ $(( id % 2 )) = 1 ]; then loss=0; else loss=0.3; fi
    netns_loss "$loss"
    if [ "$id" = 1 ]; then
      field_wait 120 gateway_discovered || fail "node-1: the gateway's components did not discover the others in 120 s"
    else
      gateway_for "$id" || continue
    fi
    field_log "run $id: loss $loss on the gateway link, recharge of node-$id"
    created=$(node_created "$(store "$id")")
    visit "$id" "$id"
    dur_of[$id]=$dur
    [ "$ph" = DONE ] || fail "node-$id: the fleet's mission is $ph, not DONE ($(tail -n 3 "$FIELD_WORK/missionctl-$id.out" | tr '\n' ' '))"
    # The twins never switch the inverter off, so a node under the parked gantry uploads before
    # the mission starts too: the mission counts what arrived while it ran.
    [ "$rec" -ge 1 ] && [ "$rec" -le "$created" ] || fail "node-$id: records_collected $rec in the fleet (1..$created expected)"
    check_node "$id" || fail "node-$id: readings not in the archive exactly once"
  done
done

# Run C: bridge SIGKILL (restarted by ipt-launch) and a 60 s outage during the mission.
netns_loss 0.3
gateway_for "$c"
field_log "run C: loss 0.3, recharge of node-$c with a bridge kill and a 60 s outage"
created=$(node_created "$(store "$c")")
( missionctl "node-$c" "$FIELD_WORK/missionctl-C.out" 400 ) &
mc_pid=$!
sleep 3
bpid=$(netns_launched_pid "$FIELD_WORK/launch-gateway.log" bridge)
[ -n "$bpid" ] && kill -KILL "$bpid" && field_log "run C: bridge (pid $bpid) killed" || fail "run C: no bridge pid in the gateway launcher's log"
field_wait 15 bash -c "[ \$(grep -c 'started bridge (pid' '$FIELD_WORK/launch-gateway.log') -ge 2 ]" ||
  fail "run C: ipt-launch did not restart the bridge"
netns_cut on
field_log "run C: bridge restarted by ipt-launch, link cut; archive holds $(node_view "$c") readings of node-$c"
sleep 60
netns_cut off
field_log "run C: link back; archive holds $(node_view "$c") readings of node-$c"
wait "$mc_pid"
field_wait 30 node_done "$c" || true
fleet_json "node-$c" "$FIELD_WORK/fleet-C.json"
read -r ph rec dur err < <(fleet_fields "$FIELD_WORK/fleet-C.json")
field_log "run C: fleet API says $ph, records_collected $rec, error ${err}"
case "$ph" in
  DONE) [ "$rec" -le "$created" ] || fail "run C: DONE with records_collected $rec of $created" ;;
  FAILED)
    [ "$err" != - ] || fail "run C: FAILED without an error text"
    # Nothing lost or doubled meanwhile: archive + node = every reading once.
    left=$(node_stored "$(store "$c")"); got=$(node_view "$c")
    [ $(( left + got )) -ge "$created" ] || fail "run C: $got in the archive + $left on the node < $created created"
    field_log "run C: second visit to node-$c"
    visit "$c" C2
    [ "$ph" = DONE ] || fail "run C: the second visit is $ph, not DONE" ;;
  *) fail "run C: the fleet's mission is $ph" ;;
esac
check_node "$c" || fail "node-$c: readings not in the archive exactly once"

ratios=""
for k in $(seq 1 "$pairs"); do
  a=$(( 2 * k - 1 )); b=$(( 2 * k ))
  da=${dur_of[$a]:-}; db=${dur_of[$b]:-}
  field_log "pair $k: without loss (node-$a) ${da:-?} s; with 30 % loss on the gateway link (node-$b) ${db:-?} s"
  if [ -n "$da" ] && [ -n "$db" ] && [ "$da" != -1 ] && [ "$db" != -1 ]; then
    ratio=$(awk -v a="$da" -v b="$db" 'BEGIN{printf "%.2f", b/a}')
    field_log "pair $k: duration ratio (loss / no loss) = $ratio (target <= 1.5)"
    ratios="$ratios $ratio"
    awk -v r="$ratio" 'BEGIN{exit !(r <= 1.5)}' || fail "pair $k: ratio $ratio > 1.5"
  else
    fail "pair $k: no duration"
  fi
done
field_log "duration ratios of $pairs pair(s):$ratios"
for h in "${NETNS_HOSTS[@]}"; do
  n=$(in_ns "$h" iptables -L -v -x -n | awk '$9 == "224.0.0.0/4" || $8 == "224.0.0.0/4" {s += $1} END {print s + 0}')
  field_log "$h: $n multicast packets counted"
  [ "$n" = 0 ] || fail "$h: $n multicast packets (0 expected)"
done
[ $rc -eq 0 ] && echo "field netns mission: PASS" || {
  echo "field netns mission: FAIL"; tail -n 5 "$FIELD_WORK"/missionctl-*.out; tail -n 15 "$FIELD_WORK"/*/log/*.log; }
exit $rc
