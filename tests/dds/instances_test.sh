#!/usr/bin/env bash
# Tier 4: a role of a profiles file carries more keyed instances than Fast DDS's default limit of
# 10 (max_instances), in two separate processes. A farm has hundreds of nodes: an archive that acks
# every node on one NodeDataAck writer, or a fleet monitor reading every node's NodeStatus, must
# not fall silent at the 11th. The publisher writes COUNT samples to each of INSTANCES keys; the
# subscriber must see every sample of every key on the reliable roles, and some sample of every
# key on the best-effort stream role.
# QOS_SET is "default" or a named set of the file; a set whose participant is a discovery-server
# CLIENT (field) gets a copy of the file pointing at a server on 127.0.0.1:PORT, which the test
# starts and stops.
#   instances_test.sh BIN_DIR PROFILES QOS_SET ROLE DOMAIN INSTANCES [PORT]
set -u
bin=${1:?}; profiles=${2:?}; qos_set=${3:?}; role=${4:?}; domain=${5:?}; instances=${6:?}; port=${7:-11900}
[ "$qos_set" = default ] && qos_set=""
participant="${qos_set:+$qos_set:}ipt_participant"
probe="$bin/ipt-dds-probe"
work=$(mktemp -d /tmp/ipt-dds-instances-XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT

# Is this set's participant a discovery-server client?
if sed -n "/profile_name=\"$participant/,/<\/participant>/p" "$profiles" | grep -q "<discoveryProtocol>CLIENT</discoveryProtocol>"; then
  command -v fastdds >/dev/null || { echo "SKIP: fastdds (fastdds-tools) not installed"; exit 77; }
  # The clients take the server's address from the site variables (as a site file exports them).
  export IPT_DS_ADDRESS=127.0.0.1 IPT_DS_PORT=$port
  timeout 80 fastdds discovery -i 0 -l 127.0.0.1 -p "$port" > "$work/server.log" 2>&1 & pids+=($!)
  sleep 1
fi
common=(--profiles "$profiles" --domain "$domain" --log-level warn)
[ -n "$qos_set" ] && common+=(--qos-set "$qos_set")
# stream is best effort: a burst of 300 samples may lose some on a loaded host, so it gets four
# rounds and needs one sample of every key; the reliable roles need every sample.
count=2; need=()
[ "$role" = stream ] && { count=4; need=(--any-sample); }
timeout 60 "$probe" "${common[@]}" sub --role "$role" --instances "$instances" --count "$count" "${need[@]}" \
    --timeout-s 45 > "$work/sub.log" 2>&1 &
sub=$!; pids+=($sub)
timeout 60 "$probe" "${common[@]}" pub --role "$role" --instances "$instances" --count "$count" --period-s 0.5 \
    --wait-match-s 20 --linger-s 3 > "$work/pub.log" 2>&1 & pids+=($!)
wait "$sub"; rc=$?
keys=$(grep -c '^instance ' "$work/sub.log")
echo "instances $role (set '${qos_set:-default}'): subscriber exit $rc, $keys of $instances keys complete"
if [ $rc -ne 0 ]; then
  tail -n 5 "$work/sub.log"; grep -i "refused\|error" "$work/pub.log" | head -n 5
fi
exit $rc
