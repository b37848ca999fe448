#!/usr/bin/env bash
# Tier 4, no root: the ChirpStack v4 MQTT integration path. A real mosquitto broker on a loopback
# port; ipt-node-sim publishes uplink events (application/<id>/device/<devEui>/event/up, base64
# data, fCnt) and takes downlinks from .../command/down; ipt-bridge subscribes; ipt-node-archive
# acknowledges over DDS. Garbage JSON, a wrong devEui, a foreign fPort and a bad topic are
# published into the broker while the upload runs and must be rejected and counted; the bridge is
# restarted (SIGTERM) mid-upload. Every reading must arrive exactly once.
#   field_link_mqtt_test.sh BIN_DIR PROFILES DOMAIN
set -u
bin=${1:?}; profiles=${2:?}; domain=${3:?}
here=$(cd "$(dirname "$0")" && pwd)
FIELD_WORK=$(mktemp -d /tmp/ipt-field-mqtt-XXXXXX)
source "$here/lib.sh"
trap 'field_cleanup; rm -rf "$FIELD_WORK"' EXIT
trap 'exit 1' INT TERM
command -v mosquitto >/dev/null || [ -x /usr/sbin/mosquitto ] || { echo "mosquitto not installed (tests/packages.txt)"; exit 1; }
mosquitto_bin=$(command -v mosquitto || echo /usr/sbin/mosquitto)
port=$((18800 + domain))
common=(--profiles "$profiles" --domain "$domain" --log-level info)
app=3a7e4f10-2b9c-4d5e-8f60-1a2b3c4d5e6f   # ChirpStack v4 application ids are UUIDs

cat > "$FIELD_WORK/mosquitto.conf" <<CONF
listener $port 127.0.0.1
allow_anonymous true
persistence false
CONF
field_start broker timeout 170 "$mosquitto_bin" -c "$FIELD_WORK/mosquitto.conf"
field_wait 10 bash -c "exec 3<>/dev/tcp/127.0.0.1/$port" 2>/dev/null || { field_log "broker did not listen on $port"; cat "$FIELD_WORK/broker.log"; exit 1; }

cat > "$FIELD_WORK/node.yaml" <<YAML
node: {radio_id: 7}
store: {path: $FIELD_WORK/node.store, history_days: 15, interval_s: 21600}
radio:
  duty_cycle: 0.1
  duplicate_probability: 0.1
  uplink: {p_good_to_bad: 0.1, p_bad_to_good: 0.3, loss_good: 0.1, loss_bad: 0.7}
  downlink: {p_good_to_bad: 0.1, p_bad_to_good: 0.3, loss_good: 0.1, loss_bad: 0.7}
upload: {report_period_s: 3, ack_timeout_s: 4, window_chunks: 3}
transport: {backend: mqtt, mqtt_port: $port, application_id: $app}
plant: {model: fixed, fixed_v: 0}
sim: {seed: 12}
YAML
cat > "$FIELD_WORK/bridge.yaml" <<YAML
store: {path: $FIELD_WORK/bridge.sqlite}
transport: {backend: mqtt, mqtt_port: $port, application_id: $app}
dds: {republish_s: 2}
YAML
cat > "$FIELD_WORK/archive.yaml" <<YAML
archive: {path: $FIELD_WORK/archive.sqlite}
YAML

start=$(date +%s)
field_start bridge timeout 170 "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge.yaml"
field_start archive timeout 170 "$bin/ipt-node-archive" "${common[@]}" --config "$FIELD_WORK/archive.yaml"
sleep 2
field_start node timeout 170 "$bin/ipt-node-sim" "${common[@]}" --config "$FIELD_WORK/node.yaml"

eui=70b3d5ff00000007
up="application/$app/device/$eui/event/up"
pub() { mosquitto_pub -h 127.0.0.1 -p "$port" -t "$1" -m "$2"; }
sleep 3
pub "$up" 'this is not json'
pub "$up" '{"deviceInfo":{"devEui":"0000000000000bad"},"fPort":10,"data":"AAAA"}'
pub "$up" '{"deviceInfo":{"devEui":"'$eui'"},"fPort":99,"data":"AAAA"}'
pub "$up" '{"deviceInfo":{"devEui":"'$eui'"},"fPort":10,"data":"!!!"}'
pub "$up" '{"deviceInfo":{"devEui":"'$eui'"},"fPort":10,"data":"AQIDBAUGBwgJCgsM"}'
pub "application/$app/device/NOTANEUI/event/up" '{}'

field_wait 60 bash -c "[ \$(sqlite3 $FIELD_WORK/archive.sqlite 'SELECT COUNT(*) FROM readings' 2>/dev/null || echo 0) -ge 10 ]" ||
  { field_log "no data reached the archive in 60 s"; tail -n 20 "$FIELD_WORK"/*.log; exit 1; }
field_log "archive has $(archive_count "$FIELD_WORK/archive.sqlite") readings: restarting the bridge"
field_stop bridge TERM
sleep 3
field_start bridge timeout 170 "$bin/ipt-bridge" "${common[@]}" --config "$FIELD_WORK/bridge.yaml"

field_wait 120 all_delivered "$FIELD_WORK/node.store" "$FIELD_WORK/archive.sqlite" ||
  field_log "not everything delivered within the time limit"
field_stop node TERM
sleep 1
rc=0
check_exactly_once "$FIELD_WORK/node.store" "$FIELD_WORK/archive.sqlite" || rc=1
for reason in "bad json" "other fPort" "bad topic" "bad CRC"; do
  if grep -q "rejected input ($reason" "$FIELD_WORK/bridge.log"; then
    field_log "bridge rejected and counted: $reason"
  else
    field_log "expected the bridge to reject '$reason'"; rc=1
  fi
done
field_log "elapsed $(( $(date +%s) - start )) s"
[ $rc -eq 0 ] && echo "field link mqtt: PASS" || { echo "field link mqtt: FAIL"; tail -n 30 "$FIELD_WORK"/*.log; }
exit $rc
