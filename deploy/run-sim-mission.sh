#!/usr/bin/env bash
# One (or several) full simulated recharge missions, every component a separate process over DDS:
# ipt-launch starts deploy/sim-local.yaml (actuator, sensor, estimator, mission with collect.bridge,
# the buried node sim on a serial modem pty, the bridge and the node archive), ipt-missionctl
# sends MISSION_RECHARGE, shows progress (moves, estimate, spread, energy) and prints a summary
# (moves, readings, final error vs the hidden receiver, efficiency, energy, duration, the duration
# at the real 3 cm/s gantry speed, node records collected, and the archive's exactly-once check).
# Called by deploy/sim-mission.sh after the build.
#   deploy/run-sim-mission.sh [--seed N] [--receiver X,Y] [--missions N] [--domain N]
#                             [--energy J] [--timeout S] [--keep-logs] [--secure]
# --secure: every component on the `secure` QoS set (DDS-Security, docs/security.md) with an identity
# of its own, made for this run by deploy/security/make-pki.sh in the run's temporary directory.
# Exit code: 0 when every mission ended DONE and the archive holds every reading the node made,
# once. Always stops every process it started.
set -euo pipefail
source "$(dirname "$0")/lib/common.sh"
BIN="$IPT_BUILD_DIR/bin"
seed=1; receiver="0.55,0.30"; missions=1; domain=${IPT_DOMAIN_ID:-30}; energy=0; timeout=120; keep=0; secure=0
usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --seed) seed=${2:?}; shift 2 ;;
    --receiver) receiver=${2:?}; shift 2 ;;
    --missions) missions=${2:?}; shift 2 ;;
    --domain) domain=${2:?}; shift 2 ;;
    --energy) energy=${2:?}; shift 2 ;;
    --timeout) timeout=${2:?}; shift 2 ;;
    --keep-logs) keep=1; shift ;;
    --secure) secure=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "run-sim-mission.sh: unknown option '$1'" >&2; usage >&2; exit 64 ;;
  esac
done
num='^[0-9]+([.][0-9]+)?$'
[[ "$seed" =~ ^[0-9]+$ ]] || { echo "--seed '$seed': expected a non-negative integer" >&2; exit 64; }
[[ "$missions" =~ ^[1-9][0-9]*$ ]] || { echo "--missions '$missions': expected a positive integer" >&2; exit 64; }
[[ "$domain" =~ ^[0-9]+$ ]] && [ "$domain" -le 232 ] || { echo "--domain '$domain': expected 0..232" >&2; exit 64; }
rx=${receiver%,*}; ry=${receiver#*,}
if ! [[ "$rx" =~ $num && "$ry" =~ $num ]] || ! awk -v x="$rx" -v y="$ry" 'BEGIN{exit !(x>=0 && x<=0.8 && y>=0 && y<=0.8)}'; then
  echo "--receiver '$receiver': expected X,Y in metres inside the 0.8 x 0.8 m workspace, e.g. 0.55,0.30" >&2; exit 64
fi
for exe in ipt-launch ipt-missionctl ipt-actuator ipt-sensor ipt-estimator ipt-mission ipt-node-sim ipt-bridge ipt-node-archive; do
  [ -x "$BIN/$exe" ] || { echo "missing $BIN/$exe: build first (deploy/sim-mission.sh does)" >&2; exit 69; }
done
command -v sqlite3 > /dev/null || { echo "sqlite3 not found: install it (deploy/packages.txt lists it)" >&2; exit 69; }

# Logs and the components' writable files (node store, modem pty link, bridge store, archive):
# sim-local.yaml puts them under $IPT_RUN_DIR.
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ipt-sim-mission.XXXXXX")
export IPT_RUN_DIR="$tmp"
launcher=""
stop_launcher() {  # TERM (the launcher stops its children), KILL after 10 s
  if [ -n "$launcher" ] && kill -0 "$launcher" 2>/dev/null; then
    kill -TERM "$launcher" 2>/dev/null || true
    for _ in $(seq 1 100); do kill -0 "$launcher" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$launcher" 2>/dev/null || true
  fi
  wait 2>/dev/null || true
}
cleanup() {
  local rc=$?
  stop_launcher
  if [ "$keep" -eq 1 ] || [ $rc -ne 0 ]; then ipt_log "component logs and files kept in $tmp (launch.log)"; else rm -rf "$tmp"; fi
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

if [ "$secure" -eq 1 ]; then
  # The identities of deploy/sim-local.yaml (its env IPT_SEC_IDENTITY) and of ipt-missionctl here.
  "$IPT_ROOT/deploy/security/make-pki.sh" --out "$tmp/pki" --days 1 gantry-1/actuator vehicle-1/sensor \
      vehicle-1/estimator vehicle-1/mission fleet/archive node-1/node-sim gateway-1/bridge operator/missionctl \
      2> "$tmp/make-pki.log" || { cat "$tmp/make-pki.log" >&2; exit 1; }
  export IPT_QOS_SET=secure IPT_SEC_DIR="$tmp/pki" IPT_SEC_IDENTITY=operator/missionctl
  ipt_log "DDS-Security on: QoS set secure, identities in $tmp/pki"
fi
cfg="$IPT_ROOT/deploy/configs"
speed_up=$(awk '/^ *speed_up:/{print $2; exit}' "$cfg/actuator-sim.yaml"); speed_up=${speed_up:-1}
speed=$(awk '/^ *speed_m_s:/{print $2; exit}' "$cfg/actuator-sim.yaml"); speed=${speed:-0.03}
sim_speed=$(awk -v a="$speed" -v b="$speed_up" 'BEGIN{print a*b}')

ipt_log "starting the simulated components (domain $domain, seed $seed, hidden receiver at $rx,$ry m; logs: $tmp/launch.log)"
# The node sim's plant and the sensor twin's must hide the receiver at the same pose.
"$BIN/ipt-launch" "$IPT_ROOT/deploy/sim-local.yaml" --domain "$domain" \
    --arg sensor=--set --arg sensor=plant.receiver_x_m="$rx" --arg sensor=--set --arg sensor=plant.receiver_y_m="$ry" \
    --arg node=--set --arg node=plant.receiver_x_m="$rx" --arg node=--set --arg node=plant.receiver_y_m="$ry" \
    --arg node=--set --arg node=sim.seed="$seed" \
    --arg sensor=--set --arg sensor=sim.seed="$seed" --arg actuator=--set --arg actuator=sim.seed="$seed" \
    --arg mission=--set --arg mission=seed="$seed" > "$tmp/launch.log" 2>&1 &
launcher=$!
start=$(date +%s.%N)
set +e
"$BIN/ipt-missionctl" --domain "$domain" --log-level warn recharge --truth "$rx,$ry" --count "$missions" \
    --energy "$energy" --timeout "$timeout" --sim-speed "$sim_speed" --real-speed "$speed" | tee "$tmp/missionctl.out"
rc=${PIPESTATUS[0]}
set -e
end=$(date +%s.%N)
if ! kill -0 "$launcher" 2>/dev/null; then
  ipt_log "the launcher stopped early:"; tail -n 40 "$tmp/launch.log" >&2; [ $rc -ne 0 ] || rc=1
fi
if [ $rc -ne 0 ]; then
  ipt_log "mission did not complete (exit $rc); last component log lines:"; grep -E "error|critical|warn" "$tmp/launch.log" | tail -n 20 >&2 || true
fi
n_done=$(grep -c '"phase":"DONE"' "$tmp/missionctl.out" || true)
# Node data: stop everything first so the node's store and the archive are final on disk.
stop_launcher
collected=$(sed -n 's/^RESULT //p' "$tmp/missionctl.out" | sed -n 's/.*"records_collected":\([0-9]*\).*/\1/p' | paste -sd' ' -)
collected_sum=$(echo "${collected:-0}" | awk '{s=0; for(i=1;i<=NF;i++) s+=$i; print s}')
store="$tmp/node-1.store" archive="$tmp/node-archive.sqlite"
created=$(awk '$1=="next_record_id"{print $2-1}' "$store" 2>/dev/null); created=${created:-0}
left=$(grep -c '^R ' "$store" 2>/dev/null || true); left=${left:-0}
read -r got distinct lo hi < <(sqlite3 -separator ' ' "$archive" \
    "SELECT COUNT(*), COUNT(DISTINCT record_id), IFNULL(MIN(record_id),0), IFNULL(MAX(record_id),0) FROM readings WHERE node='node-1'" 2>/dev/null || echo "0 0 0 0")
dups=$(sqlite3 "$archive" "SELECT IFNULL((SELECT value FROM stats WHERE name='records_duplicate'),0)" 2>/dev/null || echo "?")
echo "---- node data ----"
echo "  records collected: $collected_sum (per mission: ${collected:-none})"
echo "  node-1 readings:   $created created, $left still stored on the node"
echo "  archive:           $got readings ($distinct distinct, ids $lo..$hi), $dups duplicate deliveries dropped"
if [ "$created" -gt 0 ] && [ "$left" -eq 0 ] && [ "$got" -eq "$created" ] && [ "$distinct" -eq "$created" ] &&
   [ "$lo" -eq 1 ] && [ "$hi" -eq "$created" ]; then
  echo "  exactly once:      yes, every reading the node stored is in the archive once"
else
  echo "  exactly once:      NO"
  ipt_log "node data incomplete: the archive does not hold readings 1..$created of node-1 exactly once"; [ $rc -ne 0 ] || rc=1
fi
ipt_log "$n_done of $missions mission(s) DONE; wall time $(awk -v a="$start" -v b="$end" 'BEGIN{printf "%.1f", b-a}') s including start-up"
exit $rc
