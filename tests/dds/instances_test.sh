#!/usr/bin/env bash
# Tier 4: a role of a profiles file carries more keyed instances than Fast DDS's default limit of
# 10 (max_instances), in two separate processes. A farm has hundreds of nodes: an archive that acks
# every node on one NodeDataAck writer, or a fleet monitor reading every node's NodeStatus, must
# not fall silent at the 11th. The publisher writes COUNT samples to each of INSTANCES keys; the
# subscriber must see the last sample of every key (and every sample on reliable roles).
# A profiles file whose participant is a discovery-server CLIENT (deploy/qos/field-profiles.xml)
# is rewritten to a server on 127.0.0.1:PORT, which the test starts and stops.
#   instances_test.sh BIN_DIR PROFILES ROLE DOMAIN INSTANCES [PORT]
set -u
bin=${1:?}; profiles=${2:?}; role=${3:?}; domain=${4:?}; instances=${5:?}; port=${6:-11900}
probe="$bin/ipt-dds-probe"
work=$(mktemp -d /tmp/ipt-dds-instances-XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT

if grep -q "<discoveryProtocol>CLIENT</discoveryProtocol>" "$profiles"; then
  command -v fastdds >/dev/null || { echo "SKIP: fastdds (fastdds-tools) not installed"; exit 77; }
  sed -e "s|<address>[0-9.]*</address><port>11811</port>|<address>127.0.0.1</address><port>$port</port>|" \
      "$profiles" > "$work/profiles.xml"
  grep -q "<port>$port</port>" "$work/profiles.xml" || { echo "cannot rewrite the discovery server locator"; exit 1; }
  profiles="$work/profiles.xml"
  timeout 80 fastdds discovery -i 0 -l 127.0.0.1 -p "$port" > "$work/server.log" 2>&1 & pids+=($!)
  sleep 1
fi
common=(--profiles "$profiles" --domain "$domain" --log-level warn)
timeout 60 "$probe" "${common[@]}" sub --role "$role" --instances "$instances" --count 2 --timeout-s 45 \
    > "$work/sub.log" 2>&1 &
sub=$!; pids+=($sub)
timeout 60 "$probe" "${common[@]}" pub --role "$role" --instances "$instances" --count 2 --period-s 0.5 \
    --wait-match-s 20 --linger-s 3 > "$work/pub.log" 2>&1 & pids+=($!)
wait "$sub"; rc=$?
keys=$(grep -c '^instance ' "$work/sub.log")
echo "instances $role ($(basename "${2}")): subscriber exit $rc, $keys of $instances keys complete"
if [ $rc -ne 0 ]; then
  tail -n 5 "$work/sub.log"; grep -i "refused\|error" "$work/pub.log" | head -n 5
fi
exit $rc
